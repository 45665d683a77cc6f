"""``fsm-balance run``: the run loop (:mod:`fsm_balance.control.loop`) with the command's
options — output paths checked first, real-time pacing, progress, the panel, the log and the
summary file.

Endings and exit status: 0 (completed or stopped by a signal), 3 (fall or divergence); a fault
while running raises :class:`~fsm_balance.errors.RuntimeFault` (the CLI's exit 4) after the
summary and the log were written. The summary file is written on every ending; when its path
cannot be written at the end (the disk filled up, the folder went away) it goes to
:func:`fallback_summary_path` instead and the message names it.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from fsm_balance.config.loader import Scenario, load_scenario
from fsm_balance.control.progress import RunProgress
from fsm_balance.control.loop import EndHook, Ending, SignalStop, failure_status, finish, run_headless, tick
from fsm_balance.control.summary import RunSummary
from fsm_balance.errors import EXIT_FELL, EXIT_OK, ConfigError, Mark

if TYPE_CHECKING:  # the controller imports MuJoCo: only after the scenario validated
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.watch import Reloader
    from fsm_balance.gui.panel import Panel
    from fsm_balance.log.recorder import Recorder

PANEL_IDLE = 0.02  # [s] sleep per loop turn while the panel has paused the run
RESYNC_LAG = 1.0  # [s] behind real time (debugger, suspend): re-anchor instead of catching up


@dataclass
class RunOptions:
    config: Path
    overrides: list[str] = field(default_factory=list)
    headless: bool = True
    duration: float | None = None  # [s] simulated
    summary: Path | None = None
    log: Path | None = None
    write_log: bool = True
    host: str | None = None
    port: int = 8080
    realtime: bool | None = None
    insecure: bool = False  # a non-loopback panel without its token (anyone who reaches the port can drive it)
    watch: bool = False  # reload the scenario when its files change (panel runs only)


def default_log_path(config: Path) -> Path:
    stamp = _time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{config.stem}-{stamp}.rrd"


def fallback_summary_path(config: Path) -> Path:
    """Where the summary goes when ``--summary`` cannot be written at the end:
    ``<temp dir>/fsm-balance-<scenario>-<pid>.summary.json``."""
    return Path(tempfile.gettempdir()) / f"fsm-balance-{config.stem}-{os.getpid()}.summary.json"


def check_output(path: Path, flag: str) -> None:
    """Reject an output file ``path`` that cannot be written, naming its ``flag`` (bad input,
    before any physics). Creates the missing parent folders; leaves no new file behind."""
    if path.is_dir():
        raise ConfigError(f"'{path}' is a directory; give a file path", mark=Mark(flag, 0))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        existed = path.exists()
        with path.open("a"):
            pass
        if not existed:
            path.unlink()
    except OSError as exc:
        raise ConfigError(f"cannot write '{path}' ({exc.strerror or exc}); give a writable file path",
                          mark=Mark(flag, 0)) from None


def write_summary(summary: RunSummary, path: Path, config: Path) -> Path:
    """Write ``summary`` to ``path``, or to the fallback path if that fails; the file written."""
    text = summary.dumps() + "\n"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        return path
    except OSError as exc:
        fallback = fallback_summary_path(config)
        fallback.write_text(text)
        print(f"warning: cannot write --summary {path} ({exc.strerror or exc}); the summary is in {fallback}",
              file=sys.stderr, flush=True)
        return fallback


class Pacer:
    """Real-time pacing: each call waits for the next tick's wall-clock deadline."""

    def __init__(self) -> None:
        self.next_tick = _time.perf_counter()  # [s] perf_counter deadline of the next tick

    def restart(self) -> None:
        self.next_tick = _time.perf_counter()

    def wait(self, ctl: Controller) -> None:
        now = _time.perf_counter()
        if now > self.next_tick + ctl.dt:
            ctl.metrics.late_ticks += 1
        elif now < self.next_tick:
            _time.sleep(self.next_tick - now)
        self.next_tick += ctl.dt
        if _time.perf_counter() - self.next_tick > RESYNC_LAG:
            self.restart()


def run_scenario(options: RunOptions) -> int:
    """``fsm-balance run``: exit 0 or 3 (module docstring); raises on bad input or a fault."""
    log_path = (options.log or default_log_path(options.config)) if options.write_log else None
    if options.summary is not None:
        check_output(options.summary, "--summary")
    if log_path is not None:
        check_output(log_path, "--log")
    if options.watch and options.headless:
        raise ConfigError("reloads into the panel; drop --headless", mark=Mark("--watch", 0))
    scenario = load_scenario(options.config, options.overrides)
    recorder = None
    if log_path is not None:
        from fsm_balance.log.recorder import Recorder

        recorder = Recorder(log_path)
    realtime = (not options.headless) if options.realtime is None else options.realtime
    progress: RunProgress | None = None

    def on_end(summary: RunSummary) -> None:
        if progress is not None:
            progress.close()
        if options.summary is not None:
            write_summary(summary, options.summary, options.config)
        print(summary.short(), flush=True)

    with SignalStop() as stop:
        if options.headless:
            ending = Ending.headless(options.duration)
            pacer = Pacer() if realtime else None
            progress = RunProgress(ending.until, open_ended=ending.after_fsm)

            def on_tick(ctl: Controller) -> None:
                if pacer is not None:
                    pacer.wait(ctl)
                progress.update(ctl)

            summary = run_headless(scenario, options.duration, on_tick, stop=stop, recorder=recorder, log_path=log_path, on_end=on_end)
        else:
            summary = _run_with_panel(scenario, options, realtime, stop, recorder, log_path, on_end)
    return EXIT_FELL if summary.fell else EXIT_OK


def _run_with_panel(scenario: Scenario, options: RunOptions, realtime: bool, stop: SignalStop, recorder: Recorder | None,
                    log_path: Path | None, on_end: EndHook) -> RunSummary:
    """The paced loop with the panel: its Reset, pause and step commands between ticks; a fall
    does not end the run (the user sees it and may press Reset). With ``--watch``, a valid edit
    of the scenario's files restarts the run on it, an invalid one is shown on the panel."""
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.watch import Reloader
    from fsm_balance.gui.panel import Panel, panel_token, resolve_host

    host = resolve_host(options.host)
    ctl = Controller(scenario, recorder=recorder)
    panel = Panel(ctl, host=host, port=options.port, token=panel_token(host, options.insecure))
    panel.start()
    print(f"panel: {panel.url}", flush=True)  # the bound port (--port 0 picks a free one); the token, once
    reloader = Reloader(options.config, options.overrides, scenario) if options.watch else None
    ending = Ending(options.duration)
    pacer = Pacer()
    wall0 = _time.perf_counter()
    try:
        while (reason := ending.reason(ctl, stop)) is None:
            if realtime:
                pacer.wait(ctl)
            if reloader is not None and (reloaded := _reload(reloader, panel, ctl, recorder)) is not None:
                scenario, ctl = reloaded
                pacer.restart()
                continue
            if panel.take_reset():  # the panel's Reset: the scenario from its initial state
                ctl = Controller(scenario, recorder=recorder)
                panel.attach(ctl)
                pacer.restart()
                continue
            if panel.paused:
                _time.sleep(PANEL_IDLE)
                pacer.restart()
                continue
            tick(ctl)
            if ctl.sim_fell:
                ctl.status = ctl.sim_status
        ctl.status = reason
    except BaseException as exc:
        ctl.status = failure_status(exc)
        raise
    finally:
        if reloader is not None:
            reloader.stop()
        panel.stop()
        summary = finish(ctl, _time.perf_counter() - wall0, recorder=recorder, log_path=log_path, on_end=on_end)
    return summary



def _reload(reloader: Reloader, panel: Panel, ctl: Controller, recorder: Recorder | None) -> tuple[Scenario, Controller] | None:
    """``--watch``: the new scenario and its controller (the panel rebuilt for it) when the files
    changed and load; otherwise None, and a failed load is the panel's problem until it is fixed."""
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.watch import ConfigProblem

    result = reloader.poll()
    if result is None:
        return None
    if isinstance(result, ConfigProblem):
        problem = result.text
    else:
        try:
            new = Controller(result, recorder=recorder)
            panel.rebuild(new)
        except Exception as exc:  # a plugin's constructor or the scene: the run goes on with the old scenario
            problem = f"{result.path}: cannot start the reloaded scenario: {type(exc).__name__}: {exc}"
            if panel.ctl is not ctl:
                panel.rebuild(ctl)
        else:
            panel.messages.set_problem(None)
            panel.messages.add("success", f"reloaded {result.path.name}", source="panel")
            print(f"reloaded {result.path}", file=sys.stderr, flush=True)
            return result, new
    panel.messages.set_problem(f"reload failed, still running the previous scenario: {problem}")
    print(f"reload failed (the run goes on): {problem}", file=sys.stderr, flush=True)
    return None
