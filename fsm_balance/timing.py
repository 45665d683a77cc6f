"""Where a control tick spends its wall time: named stages from ``time.perf_counter`` marks.

:class:`TickTimer` splits one tick into consecutive stages: :meth:`TickTimer.start` opens the
tick, each :meth:`TickTimer.mark` closes the stage that ran since the previous mark, and
:meth:`TickTimer.end` counts the tick's stages (and its floor) into fixed-size histograms
(:class:`fsm_balance.quantiles.LogHistogram`: medians within 0.25 %, memory independent of the
run's length). A stage that runs inside another one (the raw solver
call inside the QP stage) is carved out of it with :meth:`TickTimer.carve`.

The raw calls are timed where they happen: :data:`SOLVER_CALL` around the daqp / PlaCo call in
the solver backends, :data:`PHYSICS_CALL` around ``mj_step`` in the simulator. Both are
:class:`Stopwatch` es the controller reads and resets once per tick (:meth:`Stopwatch.lap`); they
accumulate per thread, so a controller ticking in the panel's thread never reads the calls of
another thread.

The **floor** of a tick is what it cannot avoid: the raw solver call plus its ``mj_step`` calls;
``tick / floor`` measures the Python around them (issue 10).

Both read the wall clock (``time.perf_counter``) unless :func:`use_clock` says otherwise: on a
shared machine, ``use_clock(time.thread_time)`` makes a benchmark count only the CPU time of the
ticking thread, so preemption by other processes does not land in random stages.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from types import TracebackType

import numpy as np

from fsm_balance.quantiles import LogHistogram

STAGES: tuple[str, ...] = (
    "observe",  # panel commands, scripted pushes, simulator observation, observer, both pinocchio updates
    "fsm",  # the FSM and its states
    "qp",  # QP build and result handling (the solver facade minus the raw call)
    "solver",  # the raw daqp / PlaCo call
    "command",  # integration and servo / torque command
    "step",  # the simulator's Python around the physics (perturbations, divergence and fall checks)
    "physics",  # the raw mj_step calls
    "metrics",  # health check and run metrics
    "recorder",  # the log
    "hooks",  # end-of-tick hooks (panel snapshot, ...)
)
FLOOR_STAGES: tuple[str, ...] = ("solver", "physics")

_clock: Callable[[], float] = time.perf_counter  # [s] the default clock of timers and stopwatches


def use_clock(clock: Callable[[], float]) -> None:
    """Make ``clock`` [s] the clock of every timer and stopwatch built without one (SOLVER_CALL included)."""
    global _clock
    _clock = clock


def _default_clock() -> float:
    return _clock()


class Stopwatch:
    """Accumulates the wall time [s] spent inside ``with stopwatch:`` blocks, per thread."""

    def __init__(self, clock: Callable[[], float] = _default_clock) -> None:
        self._clock = clock  # [s]
        self._local = threading.local()

    def __enter__(self) -> Stopwatch:
        self._local.start = self._clock()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        local = self._local
        local.total = getattr(local, "total", 0.0) + (self._clock() - local.start)

    def lap(self) -> float:
        """[s] accumulated in this thread since the previous lap; resets it."""
        local = self._local
        total = getattr(local, "total", 0.0)
        local.total = 0.0
        return total


SOLVER_CALL = Stopwatch()
PHYSICS_CALL = Stopwatch()


class TickTimer:
    """Per-stage wall time [ms] of every tick, as histograms (see the module docstring)."""

    def __init__(self, stages: tuple[str, ...] = STAGES, clock: Callable[[], float] = _default_clock) -> None:
        self.stages = stages
        self._clock = clock  # [s]
        self._index = {name: i for i, name in enumerate(stages)}
        self._floor = [self._index[s] for s in FLOOR_STAGES if s in self._index]
        self._row = np.zeros(len(stages))  # [s] the open tick
        self._stage_ms = [LogHistogram() for _ in stages]  # [ms] every finished tick's stages
        self._floor_ms = LogHistogram()  # [ms] every finished tick's floor
        self._t0 = 0.0
        self._last = 0.0

    def start(self) -> None:
        """Open a tick: the first stage starts now."""
        self._row[:] = 0.0
        self._t0 = self._last = self._clock()

    def mark(self, stage: str) -> None:
        """Close ``stage``: it gets the time since the previous mark (or the start)."""
        now = self._clock()
        self._row[self._index[stage]] += now - self._last
        self._last = now

    def carve(self, outer: str, inner: str, seconds: float) -> None:
        """Move ``seconds`` [s] measured inside ``outer`` to ``inner``."""
        self._row[self._index[outer]] -= seconds
        self._row[self._index[inner]] += seconds

    def end(self) -> float:
        """Close the tick (time since the last mark is not assigned); its total [ms]."""
        total = (self._clock() - self._t0) * 1e3
        row = (self._row * 1e3).tolist()
        for histogram, ms in zip(self._stage_ms, row, strict=True):
            histogram.add(ms)
        self._floor_ms.add(sum(row[i] for i in self._floor))
        return total

    def current(self, stage: str) -> float:
        """[ms] of ``stage`` so far in the open tick."""
        return float(self._row[self._index[stage]]) * 1e3

    def __len__(self) -> int:
        return self._floor_ms.count

    def median(self, stage: str) -> float | None:
        """[ms] median of ``stage`` over every finished tick (None before the first)."""
        return self._stage_ms[self._index[stage]].median()

    def floor_median(self) -> float | None:
        """[ms] median of the raw solver call + physics of a tick (None before the first)."""
        return self._floor_ms.median()

    def medians(self) -> dict[str, float | None]:
        """[ms] median of every stage (None before the first tick)."""
        return {name: histogram.median() for name, histogram in zip(self.stages, self._stage_ms, strict=True)}
