"""The run summary: one frozen record of a finished run, serialised to the summary JSON.

:meth:`RunSummary.to_json` gives the keys of the summary file, in this order (issue 2 §7 fields
plus per-contact details): scenario, overrides, robot, control_mode, backend, fell, status,
sim_time, final_state, fsm_complete, states_visited, com_error_max, com_error_final,
com_drift_max, contacts, cop_margin_min, friction_ratio_max, friction_ratio_unbounded,
qp_failures, pushes (their number), push_log, push_recovery, timing, log, extra, faults (every
injected fault and every detected one: at, kind, target, outcome, injected).

The JSON is strict: a non-finite float (the infinite friction ratio of a lifted sole after a
fall, a NaN from a failed state) becomes ``null``, and :meth:`RunSummary.dumps` refuses to write
``NaN`` or ``Infinity``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # the controller and the simulator import MuJoCo
    from fsm_balance.control.controller import Controller
    from fsm_balance.faults.monitor import FaultOutcome
    from fsm_balance.sim.simulator import PushRecord


def strict_json(value: Any) -> Any:
    """A JSON-safe copy of ``value``: non-finite floats become None, numpy scalars and arrays
    Python numbers and lists, tuples lists, mapping keys strings, anything else its float (or text)."""
    if isinstance(value, Mapping):
        return {str(k): strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [strict_json(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    try:  # another number type
        return strict_json(float(value))
    except (TypeError, ValueError):
        return str(value)


def push_json(push: PushRecord) -> dict[str, Any]:
    """One ``push_log`` entry: time [s], body, force [N], torque [N.m], duration [s], source."""
    return {"time": push.time, "body": push.body, "force": list(push.force), "torque": list(push.torque),
            "duration": push.duration, "source": push.source}


@dataclass(frozen=True)
class ContactSummary:
    """Metrics of one contact surface over the run (``Metrics.contact_summary``)."""

    cop_margin_min: float | None  # [m] negative: the CoP left the sole (or the sole lifted)
    friction_ratio_max: float | None  # |f_t| / f_n; inf while unloaded
    friction_ratio_max_loaded: float | None  # the same while the contact carries load
    normal_force_mean: float | None  # [N]
    lifted_ticks: int
    edge_ticks: int
    samples: int


@dataclass(frozen=True)
class PushRecovery:
    """CoM error after one push, until the next one (``Metrics.push_recovery``)."""

    time: float  # [s] push start
    force: tuple[float, float, float]  # [N] world
    body: str
    com_error_peak: float  # [m]
    settle_time: float | None  # [s] after the push, back under ``threshold`` for good; None: never
    threshold: float  # [m]
    window_end: float  # [s]
    com_error_end: float  # [m]


@dataclass(frozen=True)
class RunSummary:
    """What a run did; built by :meth:`of` at every ending (normal, fall, fault, signal, error)."""

    scenario: str  # the scenario file
    overrides: tuple[str, ...]  # its --set assignments
    robot: str
    control_mode: str  # "position" or "torque"
    backend: str  # the QP backend
    fell: bool  # the simulator reported a fall or a divergence
    status: str  # "completed", "fell ...", "diverged ...", "stopped by SIGTERM", "fault: ...", "error: ..."
    sim_time: float  # [s]
    final_state: str
    fsm_complete: bool
    states_visited: tuple[str, ...]
    com_error_max: float | None  # [m] horizontal, None without a CoM reference
    com_error_final: float | None  # [m]
    com_drift_max: float | None  # [m]
    contacts: Mapping[str, ContactSummary]
    cop_margin_min: float | None  # [m] over every contact
    friction_ratio_max: float | None  # None when unbounded (see friction_ratio_unbounded) or no contact
    friction_ratio_unbounded: bool
    qp_failures: int
    pushes: tuple[PushRecord, ...]
    push_recovery: tuple[PushRecovery, ...]
    timing: Mapping[str, float | int | None]  # tick/QP/step medians [ms], realtime factor, late ticks
    log: str | None  # the .rrd log, None without one
    extra: Mapping[str, Any]  # summary sections the states added
    faults: tuple[FaultOutcome, ...] = ()  # fsm_balance/faults/monitor.py

    @classmethod
    def of(cls, ctl: Controller, wall: float, log: Path | None = None) -> RunSummary:
        """The summary of ``ctl`` now; ``wall`` [s] the run's wall time, ``log`` its .rrd file."""
        m = ctl.metrics
        m.wall_time = wall
        fr = m.friction_ratio_max()
        return cls(
            scenario=str(ctl.scenario.path),
            overrides=tuple(ctl.scenario.overrides),
            robot=ctl.module.name,
            control_mode=ctl.control_mode,
            backend=ctl.config.solver.backend,
            fell=bool(ctl.sim_fell),
            status=ctl.status,
            sim_time=round(ctl.time, 6),
            final_state=ctl.executor.curr_state,
            fsm_complete=ctl.executor.complete,
            states_visited=tuple(ctl.states_visited()),
            com_error_max=m.com_error_max if m.com_error_samples else None,
            com_error_final=m.com_error_final,
            com_drift_max=m.com_drift_max if m.com_anchor is not None else None,
            contacts={name: ContactSummary(**stats) for name, stats in m.contact_summary().items()},
            cop_margin_min=m.cop_margin_min(),
            friction_ratio_max=fr if fr is None or math.isfinite(fr) else None,
            friction_ratio_unbounded=fr is not None and not math.isfinite(fr),
            qp_failures=ctl.qp_failures,
            pushes=tuple(ctl.pushes),
            push_recovery=tuple(PushRecovery(**{**r, "force": tuple(r["force"])}) for r in m.push_recovery(ctl.pushes)),
            timing=m.timing(ctl.time),
            log=None if log is None else str(log),
            extra=ctl.summary_extra(),
            faults=ctl.faults.outcomes(bool(ctl.sim_fell)),
        )

    def to_json(self) -> dict[str, Any]:
        """The summary file's mapping (keys in the module docstring's order), strict JSON values."""
        return strict_json({
            "scenario": self.scenario, "overrides": list(self.overrides), "robot": self.robot,
            "control_mode": self.control_mode, "backend": self.backend, "fell": self.fell, "status": self.status,
            "sim_time": self.sim_time, "final_state": self.final_state, "fsm_complete": self.fsm_complete,
            "states_visited": list(self.states_visited), "com_error_max": self.com_error_max,
            "com_error_final": self.com_error_final, "com_drift_max": self.com_drift_max,
            "contacts": {name: asdict(c) for name, c in self.contacts.items()},
            "cop_margin_min": self.cop_margin_min, "friction_ratio_max": self.friction_ratio_max,
            "friction_ratio_unbounded": self.friction_ratio_unbounded, "qp_failures": self.qp_failures,
            "pushes": len(self.pushes), "push_log": [push_json(p) for p in self.pushes],
            "push_recovery": [asdict(r) for r in self.push_recovery], "timing": dict(self.timing),
            "log": self.log, "extra": dict(self.extra), "faults": [asdict(f) for f in self.faults],
        })

    def dumps(self) -> str:
        """The summary file's text (indented, strict JSON)."""
        return json.dumps(self.to_json(), indent=2, allow_nan=False)

    def short(self) -> str:
        """The one-line summary printed at the end of ``fsm-balance run``."""
        com = f"{self.com_error_max * 1e3:.2f} mm" if self.com_error_max is not None else "n/a"
        return (f"{self.status}: fell={self.fell} t={self.sim_time:.2f}s final_state={self.final_state} "
                f"com_error_max={com} qp_failures={self.qp_failures} pushes={len(self.pushes)}")

    @property
    def lifted_ticks(self) -> int:
        """Ticks any contact of the run spent unloaded, summed over the contacts."""
        return sum(c.lifted_ticks for c in self.contacts.values())

