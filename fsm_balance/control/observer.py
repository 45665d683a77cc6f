"""The observation seam: what the controller knows of the real robot each tick.

:class:`GroundTruthObserver` copies the simulator's state (perfect estimation). An estimator
(IMU + kinematics anchor point, as in the thesis' mc_rtc setup) replaces it by implementing
the same ``observe`` method; nothing else in the controller reads the simulator directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np


@dataclass
class Observation:
    """The estimated state of the real robot, pinocchio ordering (see DESIGN.md)."""

    time: float  # [s]
    q: np.ndarray
    v: np.ndarray
    wrenches: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)  # surface -> (f [N], t [N.m]), env on robot, surface frame
    contact_flags: dict[str, bool] = field(default_factory=dict)
    tau: np.ndarray | None = None  # [N.m] measured joint torques, QP joint order


class Observer(Protocol):
    def observe(self, sim_state: Any) -> Observation: ...


class GroundTruthObserver:
    """Perfect state estimation from the simulator, with optional wrench noise."""

    def __init__(self, force_noise: float = 0.0, torque_noise: float = 0.0, seed: int = 0) -> None:
        self.force_noise = force_noise  # [N] std of white noise on each force axis
        self.torque_noise = torque_noise  # [N.m] std of white noise on each torque axis
        self._rng = np.random.default_rng(seed)

    def observe(self, sim_state: Any) -> Observation:
        wrenches = {}
        for name, (f, t) in sim_state.wrenches.items():
            f = np.array(f, dtype=float)
            t = np.array(t, dtype=float)
            if self.force_noise > 0:
                f = f + self._rng.normal(0.0, self.force_noise, 3)
            if self.torque_noise > 0:
                t = t + self._rng.normal(0.0, self.torque_noise, 3)
            wrenches[name] = (f, t)
        return Observation(
            time=float(sim_state.time),
            q=np.array(sim_state.q, dtype=float),
            v=np.array(sim_state.v, dtype=float),
            wrenches=wrenches,
            contact_flags=dict(getattr(sim_state, "contact_flags", {}) or {}),
            tau=np.array(sim_state.tau, dtype=float) if getattr(sim_state, "tau", None) is not None else None,
        )
