"""Run metrics for the summary JSON: CoM error, CoP margins, friction ratios, forces, timing.

Every figure is streamed: running extrema, sums and counts, per-push windows
(:mod:`fsm_balance.control.push_recovery`) and timing histograms (:mod:`fsm_balance.quantiles`,
medians and p99 within 0.25 %), so the metrics' memory does not grow with the run's length.

Contact metrics use the measured wrench (environment on robot, surface frame) of each surface
in the controller's contact set. A contact whose normal force drops below ``min_normal_force``
counts as lifted: its CoP margin is recorded as the negative of the sole's half length (outside),
so a lifted sole can never pass as "CoP inside". A point contact (half extents (0, 0)) has its
CoP at the point (margin 0) while loaded.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from fsm_balance.control.push_recovery import PushWindows
from fsm_balance.mechanics import Wrench, cop_margin
from fsm_balance.quantiles import LogHistogram
from fsm_balance.timing import TickTimer

if TYPE_CHECKING:  # the simulator imports MuJoCo
    from fsm_balance.sim.simulator import PushRecord


def cop_in_surface(force: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """CoP (x, y) [m] in the surface frame (mechanics' zero-force rule: NaN without normal force)."""
    return Wrench(force, torque).cop()


@dataclass(frozen=True)
class ContactSample:
    """One tick's metrics of a contact (what the log and the panel show)."""

    cop: np.ndarray  # (2,) [m] surface frame; NaN without load
    cop_margin: float  # [m] negative outside the sole, or lifted
    friction_ratio: float  # |f_t| / f_n; inf when lifted
    normal_force: float  # [N]


@dataclass
class ContactStats:
    cop_margin_min: float = float("inf")  # [m]
    friction_ratio_max: float = 0.0
    friction_ratio_max_loaded: float = 0.0  # only while the contact carries a real share of the weight
    normal_force_sum: float = 0.0  # [N.tick]
    samples: int = 0
    lifted_ticks: int = 0
    edge_ticks: int = 0  # loaded ticks with the CoP within EDGE_BAND of the rectangle's edge (tipping)

    def as_dict(self) -> dict[str, Any]:
        return {
            "cop_margin_min": None if self.samples == 0 else self.cop_margin_min,
            "friction_ratio_max": None if self.samples == 0 else self.friction_ratio_max,
            "friction_ratio_max_loaded": None if self.samples == 0 else self.friction_ratio_max_loaded,
            "normal_force_mean": None if self.samples == 0 else self.normal_force_sum / self.samples,
            "lifted_ticks": self.lifted_ticks,
            "edge_ticks": self.edge_ticks,
            "samples": self.samples,
        }


EDGE_BAND = 0.001  # [m] a CoP this close to an edge counts as on it (the sole is tipping)


@dataclass
class Metrics:
    """Accumulates per-tick signals into the summary's numbers."""

    settle_time: float = 1.0  # [s] metrics start after this (initial touchdown transients)
    min_normal_force: float = 5.0  # [N] below this a contact counts as lifted
    loaded_force: float = 60.0  # [N] "loaded" for the gated friction ratio (the controller sets 10 % of the weight)
    com_error_max: float = 0.0  # [m]
    com_error_final: float | None = None  # [m]
    com_error_samples: int = 0  # CoM error samples since the metrics started
    push_windows: PushWindows = field(default_factory=PushWindows)  # the CoM error after each push
    com_anchor: np.ndarray | None = None  # [m] measured CoM when the metrics start
    com_drift_max: float = 0.0  # [m] horizontal distance of the measured CoM from com_anchor
    contacts: dict[str, ContactStats] = field(default_factory=lambda: defaultdict(ContactStats))
    tick_ms: LogHistogram = field(default_factory=LogHistogram)  # [ms] every tick's wall time (``.last``: the latest)
    qp_ms: LogHistogram = field(default_factory=LogHistogram)  # [ms] every QP solve
    sim_ms: LogHistogram = field(default_factory=LogHistogram)  # [ms] every simulator step (Python + physics)
    timer: TickTimer = field(default_factory=TickTimer)  # per-stage wall time of every tick
    late_ticks: int = 0
    wall_time: float = 0.0  # [s]

    def record_com(self, t: float, com: np.ndarray, reference: np.ndarray | None) -> float | None:
        if t >= self.settle_time:
            if self.com_anchor is None:
                self.com_anchor = np.array(com, dtype=float)
            self.com_drift_max = max(self.com_drift_max, float(np.hypot(*(com[:2] - self.com_anchor[:2]))))
        if reference is None:
            return None
        err = float(np.hypot(com[0] - reference[0], com[1] - reference[1]))
        if t >= self.settle_time:
            self.com_error_max = max(self.com_error_max, err)
            self.com_error_final = err
            self.com_error_samples += 1
            self.push_windows.sample(t, err)
        return err

    def push_started(self, t: float) -> None:
        """A push applied at ``t`` [s] (before this tick's :meth:`record_com`): it opens its recovery window."""
        self.push_windows.open(t)

    def record_contact(self, t: float, name: str, force: np.ndarray, torque: np.ndarray, half_extents: tuple[float, float]) -> ContactSample:
        point = half_extents == (0.0, 0.0)  # a point contact: its CoP is the point, no edge to tip over
        lifted = float(force[2]) < self.min_normal_force
        cop = np.zeros(2) if point and not lifted else cop_in_surface(force, torque)
        margin = -float(max(half_extents)) if lifted else cop_margin(cop, half_extents)
        ratio = float("inf") if lifted else Wrench(force, torque).friction_ratio()
        if t >= self.settle_time:
            s = self.contacts[name]
            s.samples += 1
            s.cop_margin_min = min(s.cop_margin_min, margin)
            s.friction_ratio_max = max(s.friction_ratio_max, ratio)
            if float(force[2]) >= self.loaded_force:
                s.friction_ratio_max_loaded = max(s.friction_ratio_max_loaded, ratio)
            s.normal_force_sum += float(force[2])
            s.lifted_ticks += int(lifted)
            s.edge_ticks += int(not lifted and not point and margin < EDGE_BAND)
        return ContactSample(cop, margin, ratio, float(force[2]))

    def timing(self, sim_time: float) -> dict[str, Any]:
        """Wall-time figures of the run [ms]; the floor is the raw solver call plus the raw
        ``mj_step`` calls of a tick (fsm_balance.timing), the ratios are tick / floor medians.
        Medians and p99 come from histograms: within 0.25 % of the exact ones (fsm_balance.quantiles)."""
        floor = self.timer.floor_median()
        tick = self.tick_ms.median()
        tick_p99 = self.tick_ms.quantile(0.99)
        return {
            "tick_ms_median": tick,
            "tick_ms_p99": tick_p99,
            "qp_ms_median": self.qp_ms.median(),
            "sim_step_ms_median": self.sim_ms.median(),
            "realtime_factor": (sim_time / self.wall_time) if self.wall_time > 0 else None,
            "late_ticks": self.late_ticks,
            "solver_call_ms_median": self.timer.median("solver"),
            "floor_ms_median": floor,
            "tick_floor_ratio": tick / floor if tick is not None and floor else None,
            "tick_p99_floor_ratio": tick_p99 / floor if tick_p99 is not None and floor else None,
            "stages_ms_median": self.timer.medians(),
        }

    def push_recovery(self, pushes: Sequence[PushRecord]) -> list[dict[str, Any]]:
        """Per push: peak CoM error until the next push, and how long until the error is back
        under ``push_windows.threshold`` [m] for good (None if it never settles before the next
        push); a push whose window holds no sample has no entry (fsm_balance.control.push_recovery).
        ``pushes`` are the pushes announced by :meth:`push_started`, in order."""
        windows = self.push_windows.windows
        if len(pushes) != len(windows) or any(float(p.time) != w.start for p, w in zip(pushes, windows)):
            raise ValueError(f"Metrics.push_recovery: {len(pushes)} pushes given, {len(windows)} announced through push_started "
                             "(or at other times)")
        threshold = self.push_windows.threshold
        return [{"time": w.start, "force": list(p.force), "body": p.body, "com_error_peak": w.peak,
                 "settle_time": w.settle_time(), "threshold": threshold, "window_end": w.end, "com_error_end": w.error_end}
                for p, w in zip(pushes, windows) if w.samples]

    def contact_summary(self) -> dict[str, dict[str, Any]]:
        return {name: s.as_dict() for name, s in sorted(self.contacts.items())}

    def friction_ratio_max(self) -> float | None:
        vals = [s.friction_ratio_max for s in self.contacts.values() if s.samples]
        return max(vals) if vals else None

    def cop_margin_min(self) -> float | None:
        vals = [s.cop_margin_min for s in self.contacts.values() if s.samples]
        return min(vals) if vals else None
