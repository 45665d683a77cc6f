"""Configuration of the balance's online contact estimation (``model: {estimate: true, estimation: ...}``).

The estimator itself (:class:`~fsm_balance.compliance.estimator.ContactEstimator`) keeps its own
defaults (:class:`~fsm_balance.compliance.estimator_config.EstimatorConfig`); these keys say which
samples it gets and when the law's belief follows it (:mod:`fsm_balance.balance.estimation`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from fsm_balance.config.strict import check, non_negative, positive

Axis = Literal["x", "y", "z", "tilt_x", "tilt_y", "yaw"]  # contact frame (compliance.estimator.AXES)


@dataclass(frozen=True, kw_only=True)
class EstimationConfig:
    """When a sample is valid and when the belief moves.

    - ``cop_margin`` / ``min_force``: a sample is fed only while the contact is whole: its normal
      force above ``min_force`` and its CoP at least ``cop_margin`` inside the sole (a sole
      rolling on its edge deflects the surface, not the environment).
    - ``restart_margin``: after skipped samples the estimator re-learns the contact's preload (its
      rest pose), since the surface may have landed elsewhere; only when one of them had its CoP
      closer than this to the edge or its force below ``min_force``. None: ``cop_margin`` (every
      skipped stretch). 0 keeps the preload across a CoP that only came near the edge: on a small
      palm (2.3 cm half-width) the 1 cm margin is crossed many times a sway, and restarting at each
      crossing biased its tilt estimates 10-13 % low (benchmarks/README.md, issue 13).
    - ``follow``: the contact-frame axes whose stiffness and damping the belief takes from the
      estimator. The tangential axes and the yaw are left out by default: the sole creeps on
      the pad, so their deflection is not the pad's (``benchmarks/estimator_check.py``).
    - ``confidence``: an estimate is followed once ready and its std is below this fraction of
      its value (the RLS' own confidence: the estimator has converged on that entry).
    - ``threshold``: once a followed estimate is more than this relative distance from the
      belief, the belief moves ``delay`` [s] later (so that the entries the same motion excites
      converge and move together), taking every followed estimate at once, and the gain is
      recomputed around the held reference, blended like a contact switch; at most one such
      update every ``min_interval`` [s].
    """

    cop_margin: float = field(default=0.01, metadata=check(non_negative))  # [m] CoP inside the sole edge
    min_force: float = field(default=20.0, metadata=check(non_negative))  # [N] normal force of a loaded contact
    restart_margin: float | None = field(default=None, metadata=check(non_negative))  # [m] see above
    follow: tuple[Axis, ...] = ("z", "tilt_x", "tilt_y")
    confidence: float = field(default=0.05, metadata=check(positive))  # [-] std / value of a followed estimate
    threshold: float = field(default=0.1, metadata=check(positive))  # [-] |estimate − belief| / max(both) that moves the belief
    delay: float = field(default=0.5, metadata=check(non_negative))  # [s] from the first crossing to the belief update
    min_interval: float = field(default=1.0, metadata=check(non_negative))  # [s] between two belief updates
