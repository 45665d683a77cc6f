"""``fsm-balance run``: the loop around :class:`Controller` — pacing, stop conditions, signals,
progress, the panel thread, the log and the summary JSON.
"""

from __future__ import annotations

import json
import logging
import math
import signal
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fsm_balance.config.loader import load_scenario

if TYPE_CHECKING:  # the controller imports MuJoCo: only after the scenario validated
    from fsm_balance.control.controller import Controller

log = logging.getLogger("fsm_balance.run")

EXIT_OK = 0
EXIT_FELL = 3
HEADLESS_TAIL = 3.0  # [s] simulated after the FSM ended and the last scripted push, headless default
HEADLESS_CAP = 120.0  # [s] hard cap on a headless run without --duration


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


class _Stop:
    """SIGINT/SIGTERM set a flag; the loop ends cleanly and still writes the summary and log."""

    def __init__(self) -> None:
        self.requested = False
        self.signal_name = ""
        self._old: dict[int, Any] = {}

    def __enter__(self) -> _Stop:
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


def default_log_path(config: Path) -> Path:
    stamp = _time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{config.stem}-{stamp}.rrd"


def _headless_end(ctl: Controller) -> float:
    last_push = max((p.at + p.duration for p in ctl.config.perturbations), default=0.0)
    return last_push + HEADLESS_TAIL


def summary_of(ctl: Controller, wall: float) -> dict[str, Any]:
    """The summary JSON (issue 2 §7 fields plus per-contact details)."""
    m = ctl.metrics
    m.wall_time = wall
    contacts = m.contact_summary()
    fr = m.friction_ratio_max()
    return {
        "scenario": str(ctl.scenario.path),
        "overrides": ctl.scenario.overrides,
        "robot": ctl.module.name,
        "control_mode": ctl.control_mode,
        "backend": ctl.config.solver.backend,
        "fell": bool(ctl.sim_fell),
        "status": ctl.status,
        "sim_time": round(ctl.time, 6),
        "final_state": ctl.executor.curr_state,
        "fsm_complete": ctl.executor.complete,
        "states_visited": ctl.states_visited(),
        "com_error_max": m.com_error_max if m.com_errors else None,
        "com_error_final": m.com_error_final,
        "com_drift_max": m.com_drift_max if m.com_anchor is not None else None,
        "contacts": contacts,
        "cop_margin_min": m.cop_margin_min(),
        "friction_ratio_max": fr if fr is None or math.isfinite(fr) else None,
        "friction_ratio_unbounded": fr is not None and not math.isfinite(fr),
        "qp_failures": ctl.qp_failures,
        "pushes": len(ctl.pushes),
        "push_log": ctl.pushes,
        "push_recovery": m.push_recovery(ctl.pushes),
        "timing": m.timing(ctl.time),
        "log": str(ctl.log_path) if getattr(ctl, "log_path", None) else None,
        "extra": ctl.summary_extra(),
    }


def run_scenario(options: RunOptions) -> int:
    scenario = load_scenario(options.config, options.overrides)
    from fsm_balance.control.controller import Controller

    recorder = None
    log_path: Path | None = None
    if options.write_log:
        from fsm_balance.log.recorder import Recorder

        log_path = options.log or default_log_path(options.config)
        recorder = Recorder(log_path)
    ctl = Controller(scenario, recorder=recorder)
    ctl.log_path = log_path
    panel = None
    if not options.headless:
        from fsm_balance.gui.panel import Panel, resolve_host

        host = resolve_host(options.host)
        panel = Panel(ctl, host=host, port=options.port)
        panel.start()
        print(f"panel: {panel.url}", flush=True)  # the bound port (--port 0 picks a free one)
    realtime = (not options.headless) if options.realtime is None else options.realtime
    end_time = options.duration
    if end_time is None and options.headless:
        end_time = HEADLESS_CAP
    tty = sys.stderr.isatty() and options.headless
    wall0 = _time.perf_counter()
    next_tick = wall0
    try:
        with _Stop() as stop:
            while True:
                if stop.requested:
                    ctl.status = f"stopped by {stop.signal_name}"
                    break
                if end_time is not None and ctl.time >= end_time - 1e-9:
                    ctl.status = "completed"
                    break
                if options.duration is None and options.headless and ctl.fsm_done and ctl.time >= _headless_end(ctl) and ctl.time >= ctl.fsm_done_time + HEADLESS_TAIL:
                    ctl.status = "completed"
                    break
                if realtime:
                    now = _time.perf_counter()
                    if now > next_tick + ctl.dt:
                        ctl.metrics.late_ticks += 1
                    elif now < next_tick:
                        _time.sleep(next_tick - now)
                    next_tick += ctl.dt
                    if _time.perf_counter() - next_tick > 1.0:  # far behind (debugger, suspend): re-anchor
                        next_tick = _time.perf_counter()
                if panel is not None and panel.take_reset():  # the panel's Reset: the scenario from its initial state
                    ctl = Controller(scenario, recorder=recorder)
                    ctl.log_path = log_path
                    panel.attach(ctl)
                    next_tick = _time.perf_counter()
                    continue
                if panel is not None and panel.paused:
                    _time.sleep(0.02)
                    next_tick = _time.perf_counter()
                    continue
                ctl.tick()
                if ctl.sim_fell:
                    ctl.status = ctl.sim_status
                    if panel is None:  # with the panel the user sees it and may press Reset
                        break
                if tty and ctl.ticks % 50 == 0:
                    _progress(ctl, end_time)
    except BaseException as exc:  # still close the log and write the summary, then re-raise
        ctl.status = f"error: {type(exc).__name__}: {exc}"
        _finish(ctl, options, panel, recorder, wall0, tty)
        raise
    summary = _finish(ctl, options, panel, recorder, wall0, tty)
    return EXIT_FELL if summary["fell"] else EXIT_OK


def _finish(ctl: Controller, options: RunOptions, panel: Any, recorder: Any, wall0: float, tty: bool) -> dict[str, Any]:
    """Stop the panel, write the summary (file and stdout line) and close the log with it."""
    wall = _time.perf_counter() - wall0
    if tty:
        sys.stderr.write("\n")
    if panel is not None:
        panel.stop()
    summary = summary_of(ctl, wall)
    if recorder is not None:
        recorder.close(ctl, summary)
    text = json.dumps(summary, indent=2, default=float)
    if options.summary is not None:
        options.summary.parent.mkdir(parents=True, exist_ok=True)
        options.summary.write_text(text + "\n")
    print(_short(summary), flush=True)
    return summary


def _progress(ctl: Controller, end_time: float | None) -> None:
    total = f"/{end_time:.1f}" if end_time is not None else ""
    frac = min(1.0, ctl.time / end_time) if end_time else 0.0
    bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
    sys.stderr.write(f"\r[{bar}] t={ctl.time:6.2f}{total} s  state={ctl.executor.curr_state:<20.20}")
    sys.stderr.flush()


def _short(summary: dict[str, Any]) -> str:
    com = summary["com_error_max"]
    com_txt = f"{com * 1e3:.2f} mm" if com is not None else "n/a"
    return (f"{summary['status']}: fell={summary['fell']} t={summary['sim_time']:.2f}s final_state={summary['final_state']} "
            f"com_error_max={com_txt} qp_failures={summary['qp_failures']} pushes={summary['pushes']}")
