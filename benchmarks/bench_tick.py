"""Where a control tick goes: per-stage medians, the floor and tick ÷ floor (issue 10).

Each variant is one headless ``fsm-balance run`` of the scenario (the same loop and summary,
in-process); the figures come from that run's summary ``timing``. The floor of a tick is the raw
solver call (``daqp.solve`` itself, or PlaCo's ``solve``) plus its raw ``mj_step`` calls;
everything above it is the Python around them. Variants: both backends × both control modes × without and
with the log.

With ``--clock cpu`` the stages, the tick and the floor count the ticking thread's CPU time
(``time.thread_time``): on a shared machine the wall clock adds other processes' time to random
stages. The realtime factor stays a wall-clock figure.

Run:
    python benchmarks/bench_tick.py configs/compliant_standing.yaml --duration 10 --clock cpu
    python benchmarks/bench_tick.py configs/hand_on_table.yaml --backend native --mode position --log off --json
"""

from __future__ import annotations

import argparse
import contextlib
import io
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from fsm_balance.control.runner import RunOptions, run_scenario
from fsm_balance.timing import STAGES, use_clock
from fsm_balance.errors import FsmBalanceError

BACKENDS = ("native", "placo")
MODES = ("position", "torque")
LOGS = ("off", "on")


def run_variant(config: Path, backend: str, mode: str, log: bool, duration: float, overrides: list[str], workdir: Path) -> dict[str, Any]:
    """One headless run; its summary's timing (or the error that stopped it)."""
    name = f"{backend}-{mode}-{'log' if log else 'nolog'}"
    summary = workdir / f"{name}.json"
    options = RunOptions(
        config=config,
        overrides=[*overrides, f"solver.backend={backend}", f"simulation.control_mode={mode}"],
        headless=True,
        duration=duration,
        summary=summary,
        log=workdir / f"{name}.rrd" if log else None,
        write_log=log,
    )
    row: dict[str, Any] = {"backend": backend, "mode": mode, "log": log}
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            run_scenario(options)
    except (FsmBalanceError, RuntimeError) as exc:  # a variant the scenario does not support (e.g. PlaCo + constraints)
        row["error"] = f"{type(exc).__name__}: {exc}"
        return row
    data = json.loads(summary.read_text())
    row.update(timing=data["timing"], fell=data["fell"], sim_time=data["sim_time"])
    if log:
        row["log_mb"] = (workdir / f"{name}.rrd").stat().st_size / 1e6
    return row


def _fmt(x: float | None, spec: str = "6.3f") -> str:
    return "   n/a" if x is None else format(x, spec)


def print_table(rows: list[dict[str, Any]]) -> None:
    head = ["variant", *STAGES, "floor", "tick", "p99", "tick/floor", "p99/floor", "rt×"]
    print(" | ".join(head))
    print(" | ".join("---" for _ in head))
    for r in rows:
        label = f"{r['backend']} {r['mode']} {'log' if r['log'] else 'no log'}"
        if "error" in r:
            print(f"{label} | {r['error']}")
            continue
        t = r["timing"]
        stages = [_fmt(t["stages_ms_median"][s]) for s in STAGES]
        print(" | ".join([label, *stages, _fmt(t["floor_ms_median"]), _fmt(t["tick_ms_median"]), _fmt(t["tick_ms_p99"]),
                          _fmt(t["tick_floor_ratio"], "5.2f"), _fmt(t["tick_p99_floor_ratio"], "5.2f"),
                          _fmt(t["realtime_factor"], "5.2f")]) + (" (fell)" if r["fell"] else ""))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config", type=Path, nargs="?", default=Path("configs/compliant_standing.yaml"))
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per variant [s]")
    ap.add_argument("--backend", choices=BACKENDS, action="append", help="default: both")
    ap.add_argument("--mode", choices=MODES, action="append", help="default: both")
    ap.add_argument("--log", choices=LOGS, action="append", help="default: off and on")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="stage clock: wall (perf_counter) or cpu (the ticking thread's CPU time; for a shared machine)")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = ap.parse_args(argv)
    if args.clock == "cpu":
        use_clock(time.thread_time)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_tick-") as tmp:
        for backend, mode, log in itertools.product(args.backend or BACKENDS, args.mode or MODES, args.log or LOGS):
            rows.append(run_variant(args.config, backend, mode, log == "on", args.duration, args.overrides, Path(tmp)))
            if not args.json:
                print(f"done: {backend} {mode} log {log}", file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps({"config": str(args.config), "duration": args.duration, "clock": args.clock, "rows": rows}, indent=2))
    else:
        print_table(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
