"""A push at any moment of a scenario's sequence (issue 9: "100 N push at any moment of Shift, Lift,
Reach, Approach, Balance: survived, all").

    python benchmarks/push_anytime.py configs/hand_on_table.yaml --force 100 --times 0.5:20:0.5 \\
        [--directions x,-x,y] [--body WAIST_R_S] [--tail 3] [--jobs 2 | --ray auto] [--set k=v ...] [--json out.json]

First one run without pushes records which FSM state is active at each push time; then one run per
(time, direction): the scenario's own pushes replaced by that single 0.1 s push, run until ``tail``
[s] after it. Prints a row per run (state at the push, fell, CoM error peak and 3 mm settle time of
the push, lifted ticks of registered contacts) and, per state, how many pushes it survived.
"""

from __future__ import annotations

import argparse
import json
import os
from collections import defaultdict
from pathlib import Path
from typing import Any


def _times(spec: str) -> list[float]:
    """[s] push times: start:stop:step or a comma list."""
    if ":" not in spec:
        return [float(v) for v in spec.split(",")]
    start, stop, step = (float(v) for v in spec.split(":"))
    n = round((stop - start) / step) + 1
    return [round(start + i * step, 6) for i in range(n)]


def state_timeline(config: str, overrides: list[str], until: float) -> list[tuple[float, str]]:
    """(start time [s], state) of every FSM state of a run without pushes."""
    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.loop import run_headless

    changes: list[tuple[float, str]] = []

    def on_tick(ctl: Any) -> None:
        state = str(ctl.executor.curr_state)
        if not changes or changes[-1][1] != state:
            changes.append((float(ctl.time), state))

    run_headless(load_scenario(Path(config), overrides + ["perturbations=[]"]), until, on_tick)
    return changes


def state_at(timeline: list[tuple[float, str]], t: float) -> str:
    current = timeline[0][1]
    for start, state in timeline:
        if start <= t + 1e-9:
            current = state
    return current


def push_run(job: tuple[str, list[str], float, str, float, str, float]) -> dict[str, Any]:
    """One run with a single push; its outcome (the module docstring)."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.compare import parse_direction, push_override
    from fsm_balance.control.loop import run_headless

    config, overrides, at, direction, force, body, tail = job
    push = push_override(body, [force * a for a in parse_direction(direction)], at, 0.1)
    s = run_headless(load_scenario(Path(config), overrides + [push]), at + tail).to_json()
    rec = s["push_recovery"][0] if s["push_recovery"] else {}
    return {"at": at, "dir": direction, "fell": s["fell"], "status": s["status"], "sim_time": s["sim_time"],
            "peak_mm": None if not rec else round(1e3 * rec["com_error_peak"], 1),
            "settle_s": None if not rec or rec["settle_time"] is None else round(rec["settle_time"], 2),
            "lifted": {k: v["lifted_ticks"] for k, v in s["contacts"].items() if v["lifted_ticks"]}}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("config")
    p.add_argument("--force", type=float, default=100.0, help="[N] push magnitude")
    p.add_argument("--times", default="0.5:20:0.5", help="[s] push times: start:stop:step or a comma list")
    p.add_argument("--directions", default="x,-x,y")
    p.add_argument("--body", default="WAIST_R_S")
    p.add_argument("--tail", type=float, default=3.0, help="[s] simulated after the push")
    p.add_argument("--set", action="append", default=[], help="override (as fsm-balance run)")
    p.add_argument("--jobs", type=int, default=None)
    p.add_argument("--ray", default=None)
    p.add_argument("--json", default=None, help="write the rows here")
    a = p.parse_args()
    from fsm_balance.sweep.executors import make_executor

    times = _times(a.times)
    timeline = state_timeline(a.config, a.set, max(times) + 0.1)
    jobs = [(a.config, a.set, t, d, a.force, a.body, a.tail) for t in times for d in a.directions.split(",")]
    executor = make_executor(a.jobs, a.ray)
    rows: list[dict[str, Any]] = []
    try:
        for i, job in enumerate(jobs):
            executor.submit(push_run, job, i)
        while executor.pending():
            _i, row = executor.next_done()
            row["state"] = state_at(timeline, row["at"])
            rows.append(row)
            print(json.dumps(row), flush=True)
    finally:
        executor.close()
    per: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    for r in rows:
        per[r["state"]][0] += not r["fell"]
        per[r["state"]][1] += 1
    print("state timeline:", [(round(t, 3), s) for t, s in timeline])
    for state, (ok, n) in per.items():
        print(f"{state:14s} survived {ok} of {n}")
    if a.json:
        Path(a.json).write_text(json.dumps({"timeline": timeline, "rows": sorted(rows, key=lambda r: (r["at"], r["dir"]))}, indent=1))


if __name__ == "__main__":
    main()
