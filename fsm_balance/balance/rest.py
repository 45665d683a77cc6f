"""When the compliant law may capture its reference: the robot at rest, carrying its weight.

A captured wrench that does not balance gravity would be a biased reference, so "still" means a
slow CoM (|ċ| < ``velocity_threshold``) and contact forces carrying the weight
(|Σ f_z − m g| < ``weight_tolerance`` m g), for ``settle_time``; after ``timeout`` the reference
is captured anyway. In torque mode nothing else holds a robot on compliant contacts (a
rigid-contact QP fights them, thesis §4.3.1), so the reference is the starting state
(``at_once``).
"""

from __future__ import annotations

import numpy as np

from fsm_balance.balance.compliant_config import ReferenceConfig
from fsm_balance.balance.observation import BalanceObservation
from fsm_balance.mechanics import GRAVITY_ACCELERATION


class RestDetector:
    """Counts how long the observed robot has been still; says when the reference is due."""

    def __init__(self, config: ReferenceConfig, *, at_once: bool = False) -> None:
        self.config = config
        self.at_once = at_once
        self.still_time = 0.0  # [s]
        self.waited = 0.0  # [s] since the first update

    def still(self, obs: BalanceObservation) -> bool:
        cfg = self.config
        if float(np.linalg.norm(obs.com_velocity)) >= cfg.velocity_threshold:
            return False
        weight = obs.mass * GRAVITY_ACCELERATION  # [N]
        return abs(obs.normal_load() - weight) < cfg.weight_tolerance * weight

    def update(self, obs: BalanceObservation, dt: float) -> bool:
        """Advance by ``dt`` [s]; True when the reference should be captured now."""
        self.waited += dt
        self.still_time = self.still_time + dt if self.still(obs) else 0.0
        settled = self.at_once or self.still_time >= self.config.settle_time
        return bool(obs.contacts) and (settled or self.waited >= self.config.timeout)
