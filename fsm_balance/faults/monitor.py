"""The fault monitor: injects the scenario's faults and turns each into its declared outcome.

Declared outcomes (README "Faults"), in the order a fault can escalate:

- a bad F/T sample (``ft_nan``, ``ft_dropout``, ``sensor_freeze``) is rejected by the observer and
  bridged with the last good one (:class:`~fsm_balance.control.observer.WrenchBridge`):
  ``bridged`` if the sensor is good again within ``sensor_hold`` [s];
- a failing QP (``qp_fail``) holds the last command: ``held`` if it solves again within
  ``solver.fail_hold_ticks`` ticks;
- longer, the FSM is forced into the ``on_fault`` state (mc_rtc's emergency-like fallback):
  ``fallback to <state>``; the F/T hold goes on, flagged;
- a fault the fallback cannot absorb — a second one after the fallback started (the QP failing
  ``fail_hold_ticks`` more ticks in a row, another sensor lost), or any escalation without
  ``on_fault`` — ends the run with a :class:`~fsm_balance.errors.RuntimeFault` (exit 4):
  ``unabsorbed``;
- noise and a stuck joint are not detected: ``tolerated``, or ``fell`` when the robot fell
  (exit 3) after the fault started; a fault after the run's end is ``not reached``.

A QP failing on its own (no ``qp_fail`` active) escalates the same way, and a run whose QP
failed on its own on more than ``solver.max_failure_share`` of its ticks ends as a fault
(:meth:`FaultMonitor.check_run`) instead of ``completed``. Each start, escalation and the run
check is an FSM event (``fault``), so the log's text entries show it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from fsm_balance.errors import RuntimeFault
from fsm_balance.faults.config import SENSOR_KINDS, FaultConfig
from fsm_balance.faults.inject import corrupt
from fsm_balance.sim.ft_sensors import Wrench
from fsm_balance.sim.simulator import SimState
from fsm_balance.solver.qp import SolveResult

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller


@dataclass(frozen=True)
class FaultOutcome:
    """One summary ``faults`` entry: a fault (injected, or the QP failing on its own) and what it caused."""

    at: float  # [s]
    kind: str
    target: str | None
    outcome: str  # "bridged", "held", "fallback to <state>", "unabsorbed", "tolerated", "fell", "not reached"
    injected: bool = True


@dataclass
class _Record:
    at: float  # [s]
    kind: str
    target: str | None
    injected: bool
    outcome: str | None = None  # set when the fault escalated


class FaultMonitor:
    """Per-tick fault injection and escalation of one controller (module docstring)."""

    def __init__(self, faults: tuple[FaultConfig, ...], *, on_fault: str | None, sensor_hold: float,
                 fail_hold_ticks: int, max_failure_share: float, seed: int = 0) -> None:
        self.faults = faults
        self.on_fault = on_fault
        self.sensor_hold = sensor_hold  # [s]
        self.fail_hold_ticks = fail_hold_ticks
        self.max_failure_share = max_failure_share
        self.fallback_time: float | None = None  # [s] when the FSM was forced into on_fault
        self.failed_in_row = 0  # consecutive failed QP ticks
        self.own_failures = 0  # failed QP ticks without an active qp_fail
        self._rng = np.random.default_rng(seed)
        self._records: dict[int, _Record] = {}  # fault index -> its record, once started
        self._detected: list[_Record] = []  # QP failing on its own
        self._frozen: dict[str, Wrench] = {}
        self._active: list[FaultConfig] = []  # this tick's faults
        self._active_index: list[int] = []  # their indices in ``faults``
        self._lost_sensors: set[str] = set()

    @classmethod
    def of(cls, ctl: Controller) -> FaultMonitor:
        cfg = ctl.config
        return cls(cfg.faults, on_fault=cfg.on_fault, sensor_hold=cfg.sensor_hold, fail_hold_ticks=cfg.solver.fail_hold_ticks,
                   max_failure_share=cfg.solver.max_failure_share)

    # -- the tick ------------------------------------------------------------------------
    def observe(self, ctl: Controller, state: SimState) -> SimState:
        """Start this tick's faults (and stick their joints), then ``state`` with the sensor faults applied."""
        t = ctl.time
        self._active_index = [i for i, f in enumerate(self.faults) if f.at <= t < f.end]
        self._active = [self.faults[i] for i in self._active_index]
        for i in self._active_index:
            f = self.faults[i]
            if i not in self._records:
                self._records[i] = _Record(t, f.kind, f.target, injected=True)
                if f.kind == "sensor_freeze" and f.target in state.wrenches:
                    self._frozen[f.target] = state.wrenches[f.target]
                ctl.fsm_event("fault", {"fault": f.kind, "target": f.target, "event": "start", "duration": f.duration})
        ctl.sim.hold_joints([f.target for f in self._active if f.kind == "joint_stuck"])
        return corrupt(state, self._active, self._frozen, ctl.sim.info.layout, self._rng)

    def check_observation(self, ctl: Controller) -> None:
        """Escalate an F/T sample held longer than ``sensor_hold``."""
        for surface, age in ctl.observation.held.items():
            if age > self.sensor_hold and surface not in self._lost_sensors:
                self._lost_sensors.add(surface)
                record = self._sensor_record(ctl, surface)
                self._escalate(ctl, record, f"the F/T sensor of {surface} gave no good sample for {age:.3f} s "
                                            f"(sensor_hold = {self.sensor_hold:g} s)")

    def solved(self, ctl: Controller, result: SolveResult) -> SolveResult:
        """This tick's QP result (failed while a ``qp_fail`` is active); escalates a failure run
        longer than ``fail_hold_ticks``. The controller holds the last command on a failure."""
        injected = any(f.kind == "qp_fail" for f in self._active)
        if injected:
            result = replace(result, success=False, message="qp_fail injected")
        if result.success:
            self.failed_in_row = 0
            return result
        self.failed_in_row += 1
        if not injected:
            self.own_failures += 1
        if self.failed_in_row > self.fail_hold_ticks:
            self.failed_in_row = 0
            record = self._qp_record(ctl, injected)
            self._escalate(ctl, record, f"the QP failed on {self.fail_hold_ticks + 1} ticks in a row "
                                        f"(solver.fail_hold_ticks = {self.fail_hold_ticks}): {result.message or 'no solution'}")
        return result

    def check_run(self, ctl: Controller) -> None:
        """At a normal end: a QP that failed on its own on more than ``max_failure_share`` of the ticks is a fault."""
        if ctl.ticks and self.own_failures > self.max_failure_share * ctl.ticks:
            record = _Record(ctl.time, "qp_fail", None, injected=False, outcome="unabsorbed")
            self._detected.append(record)
            message = (f"the QP failed on {self.own_failures} of {ctl.ticks} ticks without an injected fault "
                       f"(more than solver.max_failure_share = {self.max_failure_share:g})")
            ctl.fsm_event("fault", {"fault": "qp_fail", "target": None, "event": "unabsorbed", "message": message})
            raise RuntimeFault(message)

    # -- escalation ----------------------------------------------------------------------
    def _escalate(self, ctl: Controller, record: _Record, why: str) -> None:
        if self.fallback_time is None and self.on_fault is not None:
            self.fallback_time = ctl.time
            record.outcome = f"fallback to {self.on_fault}"
            ctl.fsm_event("fault", {"fault": record.kind, "target": record.target, "event": "fallback", "state": self.on_fault,
                                    "message": why})
            ctl.force_transition(self.on_fault)
            return
        record.outcome = "unabsorbed"
        after = f"in the fallback state '{self.on_fault}' (entered at t = {self.fallback_time:.3f} s)" \
            if self.fallback_time is not None else "and the scenario names no on_fault state to fall back to"
        ctl.fsm_event("fault", {"fault": record.kind, "target": record.target, "event": "unabsorbed", "message": why})
        raise RuntimeFault(f"{why} {after}")

    def _sensor_record(self, ctl: Controller, surface: str) -> _Record:
        for i, f in enumerate(self.faults):
            if f.kind in SENSOR_KINDS and f.target == surface and i in self._records and self._records[i].outcome is None:
                return self._records[i]
        record = _Record(ctl.time, "sensor_lost", surface, injected=False)
        self._detected.append(record)
        return record

    def _qp_record(self, ctl: Controller, injected: bool) -> _Record:
        if injected:
            for i in self._active_index:
                if self.faults[i].kind == "qp_fail":
                    return self._records[i]
        record = _Record(ctl.time - self.fail_hold_ticks * ctl.dt, "qp_fail", None, injected=False)
        self._detected.append(record)
        return record

    # -- the summary ---------------------------------------------------------------------
    def outcomes(self, fell: bool) -> tuple[FaultOutcome, ...]:
        """Every fault of the scenario (in order) and every detected one, with its outcome now."""
        out = []
        for i, f in enumerate(self.faults):
            r = self._records.get(i)
            out.append(FaultOutcome(f.at, f.kind, f.target, self._outcome(f, r, fell)))
        out.extend(FaultOutcome(r.at, r.kind, r.target, r.outcome or "held", injected=False) for r in self._detected)
        return tuple(out)

    def _outcome(self, f: FaultConfig, record: _Record | None, fell: bool) -> str:
        if record is None:
            return "not reached"
        if record.outcome is not None:
            return record.outcome
        if fell:
            return "fell"
        if f.kind in SENSOR_KINDS:
            return "bridged"
        return "held" if f.kind == "qp_fail" else "tolerated"
