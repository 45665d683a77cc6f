"""Drive sweep jobs on an executor, through the store, with a progress bar.

A job is a generator yielding :class:`RunSpec` and receiving each one's row: a grid point yields
one spec; a ladder yields its rungs as its walk (``search.ladder_search``) asks. Every job has one
run in flight at a time and all jobs run at once, so a bisection keeps the workers as busy as a
plain grid. A spec already in the store is answered from it without running (resume). Rows are
stored as they finish; a row whose run was interrupted (Ctrl-C reached it) is never stored and
ends the sweep with :class:`KeyboardInterrupt`.
"""

from __future__ import annotations

import sys
from collections.abc import Generator, Iterator
from contextlib import contextmanager
from dataclasses import replace

from fsm_balance.sweep.executors import Executor
from fsm_balance.sweep.metrics import row_survived
from fsm_balance.sweep.runs import INTERRUPTED, Row, RunSpec, run_spec
from fsm_balance.sweep.search import Ladder, expected_runs, ladder_search
from fsm_balance.sweep.store import Store

Job = Generator[RunSpec, Row, None]


def point_job(spec: RunSpec) -> Job:
    yield spec


def ladder_job(base: RunSpec, ladder: Ladder, criterion: str) -> Job:
    """The rungs of ``ladder`` on top of ``base``, as the walk asks for them."""
    walk = ladder_search(len(ladder.rungs), ladder.search)
    try:
        i = next(walk)
        while True:
            row = yield replace(base, overrides=(*base.overrides, *ladder.rungs[i].overrides))
            i = walk.send(row_survived(row, criterion))
    except StopIteration:
        return


def job_runs(ladder: Ladder | None) -> int:
    """Runs one job is expected to take (for the progress bar's total)."""
    return 1 if ladder is None else expected_runs(len(ladder.rungs), ladder.search)


class Progress:
    """Runs done / to do on stderr (rich), silent when stderr is not a terminal."""

    def __init__(self, total: int, label: str = "runs") -> None:
        self.enabled = sys.stderr.isatty()
        self._bar = None
        if self.enabled:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress as Bar, TextColumn, TimeElapsedColumn, TimeRemainingColumn

            self._bar = Bar(TextColumn(label), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), TimeRemainingColumn(),
                            console=Console(stderr=True), transient=False)
            self._task = self._bar.add_task(label, total=total)

    @contextmanager
    def shown(self) -> Iterator[Progress]:
        if self._bar is None:
            yield self
            return
        with self._bar:
            yield self

    def advance(self, total: int | None = None) -> None:
        if self._bar is not None:
            self._bar.update(self._task, advance=1, **({"total": total} if total is not None else {}))


def run_jobs(jobs: list[Job], executor: Executor, store: Store | None, expected: int) -> list[list[Row]]:
    """Run every job to its end; each job's rows, in the order it asked for them.

    ``expected`` is the progress bar's initial total. The executor stays open (the caller closes
    it) unless the sweep is interrupted, when its queued runs are cancelled."""
    rows: list[list[Row]] = [[] for _ in jobs]
    done = 0  # runs finished or answered from the store
    progress = Progress(expected)

    def advance(i: int, row: Row | None) -> None:
        """Feed ``row`` to job ``i`` and submit its next spec (answering from the store)."""
        nonlocal done
        while True:
            try:
                spec = next(jobs[i]) if row is None else jobs[i].send(row)
            except StopIteration:
                return
            stored = store.get(spec) if store is not None else None
            if stored is None:
                executor.submit(run_spec, spec, i)
                return
            rows[i].append(stored)
            done += 1
            progress.advance()
            row = stored

    try:
        with progress.shown():
            for i in range(len(jobs)):
                advance(i, None)
            while executor.pending():
                i, row = executor.next_done()
                if row.get("error") == INTERRUPTED:
                    raise KeyboardInterrupt
                if store is not None:
                    store.append(row)
                rows[i].append(row)
                done += 1
                progress.advance(total=max(expected, done + executor.pending()))
                advance(i, row)
    except BaseException:
        executor.close()  # cancel what is queued; the stored rows stay
        raise
    finally:
        if store is not None:
            store.close()
    return rows
