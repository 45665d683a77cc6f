"""The progress bar of a headless run on a terminal (rich): simulated time against the end, the
real-time factor, the current state. Silent when stderr is not a terminal (logs, CI, pipes).

For a run without a time limit the end is :data:`~fsm_balance.control.loop.HEADLESS_CAP` (the
FSM usually ends it earlier): the bar is then an upper bound, and the line says ``≤``.
"""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rich.progress import Progress

    from fsm_balance.control.controller import Controller

REFRESH_EVERY = 50  # [ticks] between updates of the bar (rich redraws at its own rate)


class RunProgress:
    """``update(ctl)`` from the tick hook; ``close()`` at the end (leaves the last line on screen)."""

    def __init__(self, end_time: float | None, open_ended: bool = False, enabled: bool | None = None) -> None:
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.end_time = end_time  # [s] simulated
        self._origin: tuple[float, float] | None = None  # (wall [s], simulated [s]) at the first update
        self._bar: Progress | None = None
        if not self.enabled:
            return
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        bound = "≤ " if open_ended else ""
        self._bar = Progress(TextColumn("[bold]{task.fields[state]:<20.20}"), BarColumn(),
                             TextColumn("t = {task.completed:6.2f}" + (f" / {bound}{end_time:.1f}" if end_time else "") + " s"),
                             TextColumn("{task.fields[factor]}"), TimeElapsedColumn(),
                             console=Console(stderr=True), transient=False)
        self._task = self._bar.add_task("run", total=end_time, state="", factor="")
        self._bar.start()

    def update(self, ctl: Controller) -> None:
        if self._bar is None or ctl.ticks % REFRESH_EVERY:
            return
        now = time.perf_counter()
        if self._origin is None:
            self._origin = (now, ctl.time)
        wall, simulated = now - self._origin[0], ctl.time - self._origin[1]
        factor = f"{simulated / wall:5.2f}× real time" if wall > 0.0 else ""
        self._bar.update(self._task, completed=ctl.time, state=ctl.executor.curr_state or "—", factor=factor)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
