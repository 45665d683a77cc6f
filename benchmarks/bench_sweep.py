"""Speed-up of ``fsm-balance sweep`` with more workers: the same 16-run sweep on 1 and 2 workers.

Run on an idle machine (other processes share the cores and hide the speed-up):

    python benchmarks/bench_sweep.py                       # 16 runs x {1, 2} workers, 4 s each
    python benchmarks/bench_sweep.py --runs 2 --duration 1 # smoke test of the script

The sweep is configs/compliant_standing.yaml over the compliant state's P (4 log-spaced values)
x W.force (4 values), each run ``--duration`` simulated seconds, into a fresh directory per worker
count (no resume). Wall time includes the pool's start-up (each worker imports the controller
once). The speed-up is wall(1) / wall(N); the issue asks >= 1.7 on 2 workers.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from fsm_balance.sweep.executors import make_executor
from fsm_balance.sweep.grid import cross, overrides_of, parse_grid
from fsm_balance.sweep.runs import RunSpec
from fsm_balance.sweep.schedule import point_job, run_jobs
from fsm_balance.sweep.store import Store

REPO = Path(__file__).resolve().parents[1]
CONFIG = str(REPO / "configs" / "compliant_standing.yaml")
GRID = ("states.Compliant.P=log:0.5:2:4", "states.Compliant.W.force=0.2,0.35,0.5,0.8")


def sweep_wall(specs: list[RunSpec], workers: int) -> tuple[float, int]:
    """Wall time [s] of the sweep on ``workers`` workers, and its rows with an error."""
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as out:
        wall0 = time.perf_counter()
        executor = make_executor(workers, None)
        try:
            rows = run_jobs([point_job(s) for s in specs], executor, Store(Path(out)), len(specs))
        finally:
            executor.close()
        wall = time.perf_counter() - wall0
    return wall, sum("error" in r for (r,) in rows)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=16, help="first N points of the 16-point grid (default 16)")
    p.add_argument("--duration", type=float, default=4.0, help="simulated seconds per run (default 4)")
    p.add_argument("--workers", default="1,2", help="worker counts (default 1,2)")
    a = p.parse_args()
    points = cross([parse_grid(g) for g in GRID])[: a.runs]
    specs = [RunSpec(CONFIG, overrides_of(pt), a.duration) for pt in points]
    counts = [int(w) for w in a.workers.split(",")]
    walls = {}
    print(f"{len(specs)} runs of {a.duration:g} s ({CONFIG})")
    print("workers  wall [s]  runs/s  speed-up  errors")
    for n in counts:
        walls[n], errors = sweep_wall(specs, n)
        print(f"{n:7d}  {walls[n]:8.1f}  {len(specs) / walls[n]:6.2f}  {walls[counts[0]] / walls[n]:8.2f}  {errors:6d}", flush=True)


if __name__ == "__main__":
    main()
