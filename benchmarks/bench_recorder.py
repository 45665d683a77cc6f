"""Cost of the run log: ms per Recorder.record() call (flushes included), on a real controller.

Run: python benchmarks/bench_recorder.py [CONFIG ...] [--seconds S]
Wall time includes preemption by other processes; the thread's CPU time does not (rerun's own
encoder and file-writer threads are not in either).
Default configs: configs/half_sitting.yaml, and configs/compliant_standing.yaml when present
(the balance state logs the LQR vectors, so more entries are logged).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.control.loop import Ending, run_controller
from fsm_balance.log.recorder import Recorder

ROOT = Path(__file__).resolve().parents[1]


def bench(config: Path, seconds: float) -> None:
    scenario = load_scenario(config, [])
    ctl = Controller(scenario)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.rrd"
        recorder = Recorder(path)
        wall: list[float] = []  # [s] per record() call
        thread: list[float] = []  # [s] CPU of the calling thread per call

        def record(ctl: Controller) -> None:
            t0, c0 = time.perf_counter(), time.thread_time()
            recorder.record(ctl)
            wall.append(time.perf_counter() - t0)
            thread.append(time.thread_time() - c0)

        summary = run_controller(ctl, Ending(seconds), record)
        t0 = time.perf_counter()
        recorder.close(ctl, summary)
        t_close = time.perf_counter() - t0
        size = path.stat().st_size
    costs, cpu = np.array(wall), np.array(thread)
    ticks = costs.size
    cap = recorder.capacity
    flush = np.zeros(ticks, dtype=bool)
    flush[cap - 1::cap] = True
    print(f"{config.name}: {ticks} ticks ({seconds:g} s simulated), {len(ctl.logger.entries())} log entries, "
          f"flush every {cap} ticks")
    for label, values in (("wall", costs * 1e3), ("CPU of the calling thread", cpu * 1e3)):
        steady = values[1:][~flush[1:]]
        print(f"  {label}: mean {values[1:].mean():.3f} ms per call (flushes amortized, first call excluded); "
              f"median {np.median(steady):.3f} ms, p99 {np.percentile(steady, 99):.3f} ms without flushes; "
              f"flush {values[flush].mean():.1f} ms (rows to send jobs; the sends are spread over the next ticks)")
    print(f"  first call (static data, blueprint): {costs[0] * 1e3:.1f} ms; close: {t_close * 1e3:.1f} ms; "
          f"file {size / 1e6:.2f} MB ({size / seconds / 1e6:.2f} MB per simulated s)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("configs", nargs="*", type=Path)
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per config")
    args = parser.parse_args()
    configs = args.configs or [p for p in (ROOT / "configs/half_sitting.yaml", ROOT / "configs/compliant_standing.yaml") if p.exists()]
    for config in configs:
        bench(config, args.seconds)


if __name__ == "__main__":
    main()
