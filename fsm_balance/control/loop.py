"""The run loop: tick a controller until an ending, then build the summary and close the log.

Every way of running a scenario goes through here: ``fsm-balance run`` (headless, and the paced
loop with the panel, which shares :class:`Ending`, :func:`tick` and :func:`finish`),
``fsm-balance compare``, the tuning and benchmark scripts, and the scenario tests.

Endings, checked before each tick in this order: a signal (``stopped by SIGTERM``), the time
limit ``until`` (``completed``), and, for a headless run without a time limit, the FSM's end
(``completed``, :data:`HEADLESS_TAIL` after the FSM completed and after the last scripted push
ended, at most :data:`HEADLESS_CAP`). After each tick: a fall or divergence the simulator reports
(its message). A :class:`~fsm_balance.errors.FsmBalanceError` raised inside a tick becomes a
:class:`~fsm_balance.errors.RuntimeFault` (status ``fault: ...``); any other exception ends the
run with status ``error: ...``. A run that reached ``completed`` with its QP failing on its own on
more than ``solver.max_failure_share`` of the ticks is a fault too
(:meth:`~fsm_balance.faults.monitor.FaultMonitor.check_run`). In every case the summary is built and the log closed (with the
summary) before the exception goes on.
"""

from __future__ import annotations

import signal
import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fsm_balance.control.summary import RunSummary
from fsm_balance.errors import ConfigError, FsmBalanceError, RuntimeFault

if TYPE_CHECKING:  # the controller imports MuJoCo: only once a scenario validated
    from fsm_balance.config.loader import Scenario
    from fsm_balance.control.controller import Controller
    from fsm_balance.log.recorder import Recorder

HEADLESS_TAIL = 3.0  # [s] simulated after the FSM ended and the last scripted push, headless default
HEADLESS_CAP = 120.0  # [s] hard cap on a headless run without a time limit
TIME_EPS = 1e-9  # [s] "reached" tolerance on the accumulated controller clock

TickHook = Callable[["Controller"], None]
EndHook = Callable[[RunSummary], None]


class SignalStop:
    """SIGINT/SIGTERM set a flag (inside ``with``); the loop ends cleanly at the next tick."""

    def __init__(self) -> None:
        self.requested = False
        self.signal_name = ""
        self._old: dict[int, Any] = {}

    def __enter__(self) -> SignalStop:
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread
                pass
        return self

    def _handle(self, signum: int, _frame: Any) -> None:
        self.requested = True
        self.signal_name = signal.Signals(signum).name

    def __exit__(self, *exc: Any) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


@dataclass(frozen=True)
class Ending:
    """When a run ends (module docstring): a time limit, and the FSM's end for headless runs."""

    until: float | None  # [s] simulated; None: no limit
    after_fsm: bool = False  # also end HEADLESS_TAIL after the FSM and the scripted pushes ended

    @classmethod
    def headless(cls, until: float | None) -> Ending:
        """``until``, or without it the FSM's end capped at HEADLESS_CAP."""
        return cls(until) if until is not None else cls(HEADLESS_CAP, after_fsm=True)

    def reason(self, ctl: Controller, stop: SignalStop | None = None) -> str | None:
        """The status the run ends with before the next tick, None to go on."""
        if stop is not None and stop.requested:
            return f"stopped by {stop.signal_name}"
        if self.until is not None and ctl.time >= self.until - TIME_EPS:
            return "completed"
        if self.after_fsm and ctl.fsm_done and ctl.time >= last_push_end(ctl) + HEADLESS_TAIL \
                and ctl.time >= ctl.fsm_done_time + HEADLESS_TAIL:
            return "completed"
        return None


def last_push_end(ctl: Controller) -> float:
    """[s] when the last scripted push stops acting (0 without one)."""
    return max((p.at + p.duration for p in ctl.config.perturbations), default=0.0)


def tick(ctl: Controller) -> None:
    """One controller tick; an FsmBalanceError raised inside it is a RuntimeFault."""
    try:
        ctl.tick()
    except RuntimeFault:
        raise
    except FsmBalanceError as exc:
        what = exc.detail if isinstance(exc, ConfigError) and exc.mark is None else str(exc)  # no "<config>:" prefix
        raise RuntimeFault(f"at t = {ctl.time:.3f} s in state '{ctl.executor.curr_state}': {what}") from exc


def failure_status(exc: BaseException) -> str:
    """The summary status of a run ended by ``exc``."""
    if isinstance(exc, RuntimeFault):
        return f"fault: {exc}"
    return f"error: {type(exc).__name__}: {exc}"


def finish(ctl: Controller, wall: float, *, recorder: Recorder | None = None, log_path: Path | None = None,
           on_end: EndHook | None = None) -> RunSummary:
    """The summary of the ended run (``wall`` [s] its wall time); the log is closed with it, then
    ``on_end`` gets it (even when closing the log failed)."""
    summary = RunSummary.of(ctl, wall, log_path)
    try:
        if recorder is not None:
            recorder.close(ctl, summary.to_json())
    finally:
        if on_end is not None:
            on_end(summary)
    return summary


def run_controller(ctl: Controller, ending: Ending, on_tick: TickHook | None = None, *, stop: SignalStop | None = None,
                   recorder: Recorder | None = None, log_path: Path | None = None, on_end: EndHook | None = None) -> RunSummary:
    """Tick ``ctl`` until ``ending`` (or a fall); ``on_tick(ctl)`` after every tick. ``recorder``
    is the controller's log (closed here with the summary), ``log_path`` its file."""
    wall0 = _time.perf_counter()
    try:
        while (reason := ending.reason(ctl, stop)) is None:
            tick(ctl)
            if on_tick is not None:
                on_tick(ctl)
            if ctl.sim_fell:
                reason = ctl.sim_status
                break
        if reason == "completed":
            ctl.faults.check_run(ctl)  # a QP failing on too many ticks is a fault, not "completed"
        ctl.status = reason
    except BaseException as exc:
        ctl.status = failure_status(exc)
        finish(ctl, _time.perf_counter() - wall0, recorder=recorder, log_path=log_path, on_end=on_end)
        raise
    return finish(ctl, _time.perf_counter() - wall0, recorder=recorder, log_path=log_path, on_end=on_end)


def run_headless(scenario: Scenario, until: float | None = None, on_tick: TickHook | None = None, *,
                 stop: SignalStop | None = None, recorder: Recorder | None = None, log_path: Path | None = None,
                 on_end: EndHook | None = None) -> RunSummary:
    """Run ``scenario`` headless until ``until`` [s] simulated (None: the FSM's end, see
    :meth:`Ending.headless`) or a fall; the summary. Raises RuntimeFault on a fault while running
    (after ``on_end`` got the summary)."""
    from fsm_balance.control.controller import Controller

    ctl = Controller(scenario, recorder=recorder)
    return run_controller(ctl, Ending.headless(until), on_tick, stop=stop, recorder=recorder, log_path=log_path, on_end=on_end)
