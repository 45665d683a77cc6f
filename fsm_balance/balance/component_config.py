"""Typed configuration of the compliant balance's driver: the law's keys (:class:`CompliantLawConfig`)
plus the tasks, contact set and moving-reference keys of whoever drives it — the persistent
:class:`~fsm_balance.balance.component.BalanceComponent` or the ``CompliantBalance`` state.

The scenario's top-level ``balance: {state: <name>}`` names a state definition of this type; its
config is the component's (``states/compliant_balance.py`` documents the keys).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from fsm_balance.balance.compliant_config import CompliantLawConfig
from fsm_balance.balance.predicted_wrench import ConstraintsConfig
from fsm_balance.config.strict import check, non_negative, positive, ref
from fsm_balance.fsm.state import StateConfig


@dataclass(frozen=True, kw_only=True)
class PDTaskConfig:
    stiffness: float = field(default=100.0, metadata=check(non_negative))  # [1/s^2] k_p of eq. 5.7/5.8
    damping: float = field(default=30.0, metadata=check(non_negative))  # [1/s] k_d
    weight: float = field(default=10.0, metadata=check(non_negative))


@dataclass(frozen=True, kw_only=True)
class CompliantBalanceConfig(StateConfig, CompliantLawConfig):
    contacts: tuple[str, ...] = field(default=(), metadata=ref("surface"))  # () = the controller's contacts
    force_noise: float = field(default=0.0, metadata=check(non_negative))  # [N] std, added to measured forces
    torque_noise: float = field(default=0.0, metadata=check(non_negative))  # [N.m] std
    com_task: PDTaskConfig = field(default_factory=PDTaskConfig)
    base_task: PDTaskConfig = field(default_factory=PDTaskConfig)
    contact_weight: float = field(default=1e4, metadata=check(positive))
    constraints: ConstraintsConfig = field(default_factory=ConstraintsConfig)
    duration: float | None = field(default=None, metadata=check(positive))  # [s] the state completes after; None: never (the component ignores it)
    contact_feedback: Literal["control", "measured"] = "control"  # contact kinematics: the QP robot (thesis fig. 3.7) or the observed one
    enabled: bool = True
    # moving CoM reference (a motion state's com task handed to the component): re-capture the
    # reduced model and gain every ``relinearize_period`` [s] while the reference moves faster than
    # ``moving_speed`` [m/s], installed ``relinearize_latency`` [s] after (computed
    # off the tick); None: linearise once per contact set only
    relinearize_period: float | None = field(default=0.5, metadata=check(positive))
    moving_speed: float = field(default=0.002, metadata=check(non_negative))  # [m/s]
    relinearize_latency: float = field(default=0.05, metadata=check(positive))  # [s] a re-linearisation computed off the tick is installed this much later
    # the balanced contacts' reference wrenches between captures (balance/wrench_feedforward.py):
    # "trajectory" follows the equilibrium of the moving reference (its c̈*) and of the sensed
    # contacts outside the balanced set (an AddContact approach); "capture": fixed at the capture
    reference_wrenches: Literal["trajectory", "capture"] = "trajectory"
    # an AddContact touch as a known external wrench until it is balanced (with "trajectory"):
    # "none"; "normal": its force along the touching surface's normal, applied at the surface origin
    # (the environment's push-back); "wrench": its whole measured wrench. The tangential force and the
    # moment of a touch are mostly the robot's own doing (the palm braced against the table), and
    # feeding them forward closes a loop on that internal force: on hand_on_table "wrench" grows the
    # palm's backward force to -40 N (friction 0.33) and walks its CoP towards the edge, "normal"
    # holds it at -13 N (0.14) (benchmarks/README.md, "The balance under every state")
    external_wrenches: Literal["none", "normal", "wrench"] = "none"
