"""Balance control laws as components: typed configs and observations in,
task targets out; no robot model, MuJoCo or FSM inside. The states ``CompliantBalance`` and
``RigidStabilizer`` (``states/``) build the observations from ``ctl`` and drive the tasks.

- the thesis' compliant law: :class:`CompliantLaw` (reference capture, x^Δ/z^Δ/y^Δ, LQR gain,
  switch blend) and :class:`PredictedWrenchLimits` (QP rows on the predicted contact wrenches);
- mc_rtc's LIPM stabilizer: :class:`DCMFeedback`, :func:`distribute_wrench`, :class:`CoMCommand`,
  :func:`force_difference`.
"""

from fsm_balance.balance.blend import PDTargets, SwitchBlend, smoothstep
from fsm_balance.balance.compliant_config import CompliantLawConfig, overlay
from fsm_balance.balance.compliant_law import BalanceCommand, CompliantLaw, GainInfo
from fsm_balance.balance.distribution import Distribution, FootContact, distribute_wrench
from fsm_balance.balance.feedback import BalanceReference, Feedback, LawOutput
from fsm_balance.balance.foot_damping import ForceDifference, force_difference
from fsm_balance.balance.lipm import CoMCommand, DCMFeedback, desired_force
from fsm_balance.balance.observation import BalanceObservation, ContactObservation, theta
from fsm_balance.balance.predicted_wrench import ConstraintsConfig, PredictedWrenchLimits

__all__ = [
    "BalanceCommand",
    "BalanceObservation",
    "BalanceReference",
    "CoMCommand",
    "CompliantLaw",
    "CompliantLawConfig",
    "ConstraintsConfig",
    "ContactObservation",
    "DCMFeedback",
    "Distribution",
    "Feedback",
    "FootContact",
    "ForceDifference",
    "GainInfo",
    "LawOutput",
    "PDTargets",
    "PredictedWrenchLimits",
    "SwitchBlend",
    "desired_force",
    "distribute_wrench",
    "force_difference",
    "overlay",
    "smoothstep",
    "theta",
]
