"""The observation seam: what the controller knows of the real robot each tick.

:class:`GroundTruthObserver` copies the simulator's state (perfect estimation). An estimator
(IMU + kinematics anchor point, as in the thesis' mc_rtc setup) replaces it by implementing
the same ``observe`` method; nothing else in the controller reads the simulator directly.

Bad F/T samples are rejected and bridged (issue 14): a sample that is not finite, missing (a
sensor that reported before and not now: a dropout) or frozen (bit-identical to the previous
one and not zero, which a live sensor on a moving robot never gives) is replaced by the last good
sample of that surface, and :attr:`Observation.held` says for how long [s] it has been held. The
controller's fault monitor (:mod:`fsm_balance.faults.monitor`) escalates a hold longer than the
scenario's ``sensor_hold``.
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
    held: dict[str, float] = field(default_factory=dict)  # surface -> [s] its wrench is the last good sample since


class Observer(Protocol):
    def observe(self, sim_state: Any) -> Observation: ...


class WrenchBridge:
    """Rejects bad F/T samples and bridges them with the last good one (module docstring)."""

    def __init__(self) -> None:
        self._good: dict[str, tuple[np.ndarray, np.ndarray, float]] = {}  # surface -> (f [N], t [N.m], time [s])
        self._raw: dict[str, np.ndarray] = {}  # surface -> the previous raw sample (f, t) stacked

    def filter(self, time: float, samples: dict[str, tuple[np.ndarray, np.ndarray]]) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], dict[str, float]]:
        """(wrenches, held) of this tick from the raw ``samples`` at ``time`` [s]."""
        wrenches: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        held: dict[str, float] = {}
        for name in [*samples, *(n for n in self._good if n not in samples)]:  # the sensors' order
            sample = samples.get(name)
            raw = None if sample is None else np.concatenate(sample)
            frozen = raw is not None and name in self._raw and np.any(raw != 0.0) and np.array_equal(raw, self._raw[name])
            if raw is not None:
                self._raw[name] = raw
            if raw is not None and np.all(np.isfinite(raw)) and not frozen:
                self._good[name] = (sample[0], sample[1], time)
                wrenches[name] = sample
            elif name in self._good:
                f, t, since = self._good[name]
                wrenches[name] = (f.copy(), t.copy())
                held[name] = time - since
        return wrenches, held


class GroundTruthObserver:
    """Perfect state estimation from the simulator, with optional wrench noise; bad F/T samples
    are bridged (:class:`WrenchBridge`)."""

    def __init__(self, force_noise: float = 0.0, torque_noise: float = 0.0, seed: int = 0) -> None:
        self.force_noise = force_noise  # [N] std of white noise on each force axis
        self.torque_noise = torque_noise  # [N.m] std of white noise on each torque axis
        self._rng = np.random.default_rng(seed)
        self._bridge = WrenchBridge()

    def observe(self, sim_state: Any) -> Observation:
        samples = {}
        for name, (f, t) in sim_state.wrenches.items():
            f = np.array(f, dtype=float)
            t = np.array(t, dtype=float)
            if self.force_noise > 0:
                f = f + self._rng.normal(0.0, self.force_noise, 3)
            if self.torque_noise > 0:
                t = t + self._rng.normal(0.0, self.torque_noise, 3)
            samples[name] = (f, t)
        wrenches, held = self._bridge.filter(float(sim_state.time), samples)
        return Observation(
            time=float(sim_state.time),
            q=np.array(sim_state.q, dtype=float),
            v=np.array(sim_state.v, dtype=float),
            wrenches=wrenches,
            contact_flags=dict(getattr(sim_state, "contact_flags", {}) or {}),
            tau=np.array(sim_state.tau, dtype=float) if getattr(sim_state, "tau", None) is not None else None,
            held=held,
        )
