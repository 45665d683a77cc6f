"""One run of a sweep: a frozen :class:`RunSpec` in, a :data:`Row` (a JSON-able dict) out.

A row is ``{"config", "duration", "overrides", "summary", "rerun"}``, plus ``"error"`` (and the
last lines of its ``"traceback"`` or stderr) when the run did not finish: a configuration error, an exception in the loop, a crash of the process (a
signal) or a wall-clock timeout all become a row, never a lost sweep. ``rerun`` is the exact
``fsm-balance run`` command line that reproduces the row.

Each run executes in a child process forked from a clean single-threaded server (the
``forkserver`` start method, the controller modules preloaded) so that a segfault in native code
kills only that run and a timeout can stop a run blocked anywhere. The loop itself is behind one
adapter, :func:`_summary`.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shlex
import sys
import tempfile
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from fsm_balance.control.summary import RunSummary

Row = dict[str, Any]

INTERRUPTED = "interrupted"  # a row's error when SIGINT/SIGTERM stopped its run: never stored
_PRELOAD = ["fsm_balance.control.controller"]
_STDERR_TAIL = 2000  # [characters] of a failed run's stderr kept in its row


@dataclass(frozen=True)
class RunSpec:
    """A scenario file, its ``--set`` overrides (applied in order) and how long to run it."""

    config: str
    overrides: tuple[str, ...] = ()
    duration: float | None = None  # [s] simulated; None: the headless default of `fsm-balance run`
    timeout: float | None = None  # [s] wall clock; None: no limit

    def key(self) -> str:
        """Identity of the run in a store (the timeout is not part of it)."""
        return json.dumps([self.config, list(self.overrides), self.duration])

    def rerun(self) -> str:
        """The ``fsm-balance run`` command line reproducing this run."""
        words = ["fsm-balance", "run", self.config, "--headless", "--no-log"]
        if self.duration is not None:
            words += ["--duration", f"{self.duration:g}"]
        for o in self.overrides:
            words += ["--set", o]
        return shlex.join(words)


def _summary(config: str, overrides: list[str], duration: float | None, path: Path) -> dict[str, Any]:
    """THE adapter onto the run loop: one headless run (:func:`~fsm_balance.control.loop.run_headless`,
    the loop ``fsm-balance run --headless`` uses), its summary JSON. The summary is also written to
    ``path`` as the run ends, so a run that faults still leaves its partial summary for the row."""
    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.loop import run_headless

    def keep(summary: RunSummary) -> None:
        path.write_text(summary.dumps())

    return run_headless(load_scenario(config, overrides), until=duration, on_end=keep).to_json()


def _child(spec: RunSpec, out: str) -> None:
    """In the child: run, write ``{"summary": ...}`` or ``{"error": ...}`` to ``out`` (strict JSON)."""
    from fsm_balance.control.summary import strict_json

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    result: dict[str, Any]
    try:
        summary = _summary(spec.config, list(spec.overrides), spec.duration, Path(out + ".summary"))
        status = str(summary.get("status", ""))
        result = {"summary": summary, **({"error": INTERRUPTED} if status.startswith("stopped by") else {})}
    except KeyboardInterrupt:  # Ctrl-C reached the loop itself (a loop without a SIGINT handler)
        result = {"error": INTERRUPTED}
    except BaseException as exc:  # noqa: BLE001 - every failure is a row
        partial = Path(out + ".summary")
        result = {"error": f"{type(exc).__name__}: {exc}",
                  "traceback": "".join(traceback.format_exception(exc))[-_STDERR_TAIL:]}
        if partial.is_file():  # the loop raised after some ticks: keep what it measured
            result["summary"] = json.loads(partial.read_text())
    Path(out).write_text(json.dumps(strict_json(result)))
    sys.stderr.flush()


_context: multiprocessing.context.BaseContext | None = None


def _forkserver() -> multiprocessing.context.BaseContext:
    global _context
    if _context is None:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(_PRELOAD)
        _context = ctx
    return _context


def run_spec(spec: RunSpec) -> Row:
    """Run ``spec`` in a child process; the row (with ``error`` when it failed)."""
    row: Row = {"config": spec.config, "duration": spec.duration, "overrides": list(spec.overrides), "rerun": spec.rerun()}
    with tempfile.TemporaryDirectory(prefix="fsm-sweep-") as tmp:
        out = str(Path(tmp) / "result.json")
        err_path = Path(tmp) / "stderr.txt"
        proc = _forkserver().Process(target=_child_with_stderr, args=(spec, out, str(err_path)), daemon=True)
        proc.start()
        try:
            proc.join(spec.timeout)
            timed_out = proc.is_alive()
        finally:
            if proc.is_alive():  # timed out, or the caller was interrupted
                proc.kill()
                proc.join()
        if timed_out:
            row["error"] = f"timeout: no result after {spec.timeout:g} s wall clock"
        elif Path(out).is_file():
            result = json.loads(Path(out).read_text())
            row.update(result)
        else:
            tail = err_path.read_text(errors="replace")[-_STDERR_TAIL:] if err_path.is_file() else ""
            row["error"] = f"crashed: exit code {proc.exitcode}" + (f" ({_signal_name(-proc.exitcode)})" if proc.exitcode < 0 else "")
            row["traceback"] = tail
    row.setdefault("summary", None)
    return row


def _child_with_stderr(spec: RunSpec, out: str, err: str) -> None:
    """The child's stderr goes to a file (no progress bar, and a crash leaves its last words)."""
    fd = os.open(err, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 2)
    os.close(fd)
    _child(spec, out)


def _signal_name(number: int) -> str:
    import signal

    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"
