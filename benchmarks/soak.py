"""Soak: every shipped scenario for one simulated hour headless, two scenarios at a time.

    python benchmarks/soak.py                       # 60 simulated minutes, every configs/*.yaml
    python benchmarks/soak.py --minutes 5 hand_on_table contact_sequence --json soak.json

Each scenario runs through :func:`fsm_balance.control.loop.run_headless` with its ``.rrd`` log
(in ``--log-dir``, a temporary folder by default; none with ``--no-log``) in a worker process
(``--jobs``, default 2: the machine's cores). Reported per scenario (issue 14 §5): the ending (fall), the CoM drift [mm] (the
horizontal distance of the CoM from where it was at the end of the first window, at the end of
the run), the contact-force drift [N] (each contact's mean normal force, last window minus
first window, the largest magnitude), the tick-time median growth and the memory (RSS) growth
[%] from the first to the last window, and the log size [MB]. A window is ten simulated minutes,
or a sixth of the run when it is shorter than an hour. Targets (issue 14): no fall, CoM drift
under 3 mm, tick median and memory growth under 5 %; ``--check`` exits 1 when one is missed.
The probe keeps running sums and a tick-time histogram, not per-tick lists, so that it does not
itself grow the memory it measures.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

from typing import TYPE_CHECKING

import numpy as np

from fsm_balance.quantiles import LogHistogram

if TYPE_CHECKING:  # imported in the workers only (MuJoCo)
    from fsm_balance.control.controller import Controller

ROOT = Path(__file__).resolve().parents[1]
WINDOW = 600.0  # [s] simulated: the first and last windows compared
TARGET_COM_DRIFT = 3e-3  # [m]
TARGET_GROWTH = 5.0  # [%] tick median and memory
PAGE = 4096  # [B] /proc/self/statm unit on Linux


def rss_bytes() -> int:
    """[B] this process's resident memory."""
    return int(Path("/proc/self/statm").read_text().split()[1]) * PAGE


@dataclass(frozen=True)
class SoakResult:
    scenario: str
    status: str
    fell: bool
    sim_time: float  # [s]
    com_drift_mm: float | None  # [mm] end of run vs end of the first window
    force_drift_n: float | None  # [N] largest |mean normal force, last window - first window| over the contacts
    tick_median_growth_pct: float | None  # [%]
    memory_growth_pct: float | None  # [%] RSS at the end of the last window vs the end of the first
    log_mb: float  # [MB]

    def misses(self) -> list[str]:
        """The issue 14 targets this run missed."""
        out = ["fell"] if self.fell else []
        if self.com_drift_mm is not None and self.com_drift_mm > TARGET_COM_DRIFT * 1e3:
            out.append(f"CoM drift {self.com_drift_mm:.2f} mm")
        for name, value in (("tick median", self.tick_median_growth_pct), ("memory", self.memory_growth_pct)):
            if value is not None and value > TARGET_GROWTH:
                out.append(f"{name} growth {value:.1f} %")
        return out


class Probe:
    """An ``on_tick`` hook: the first and last windows' tick times (a histogram: medians within
    0.25 %) and normal-force sums, so that the probe itself does not grow while it measures memory."""

    def __init__(self, until: float, window: float) -> None:
        self.first_end, self.last_start = window, until - window
        self.ticks: dict[str, LogHistogram] = {"first": LogHistogram(), "last": LogHistogram()}
        self.forces: dict[str, dict[str, list[float]]] = {"first": {}, "last": {}}  # [N sum, ticks] per surface
        self.rss: dict[str, int] = {}
        self.com_anchor: np.ndarray | None = None
        self.com_last: np.ndarray | None = None

    def __call__(self, ctl: Controller) -> None:
        t = ctl.time
        which = "first" if t <= self.first_end else "last" if t > self.last_start else None
        if which is None:
            return
        self.ticks[which].add(ctl.metrics.tick_ms.last)
        for surface, (f, _t) in ctl.observation.wrenches.items():
            total = self.forces[which].setdefault(surface, [0.0, 0.0])
            total[0] += float(f[2])
            total[1] += 1.0
        com = ctl.real.com()[:2].copy()
        if which == "first":
            self.com_anchor = com
        else:
            self.com_last = com
        self.rss[which] = rss_bytes()


def growth(first: float, last: float) -> float:
    """[%] from ``first`` to ``last``."""
    return 100.0 * (last - first) / first


def fmt(value: float | None, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)


def soak_one(name: str, minutes: float, log_dir: str | None) -> SoakResult:
    """One scenario's soak; ``log_dir`` None: no log."""
    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.loop import run_headless
    from fsm_balance.errors import RuntimeFault
    from fsm_balance.log.recorder import Recorder

    until = minutes * 60.0
    probe = Probe(until, min(WINDOW, until / 6.0))
    log = None if log_dir is None else Path(log_dir) / f"{name}.rrd"
    got = []
    try:
        run_headless(load_scenario(ROOT / "configs" / f"{name}.yaml"), until=until, on_tick=probe,
                     recorder=None if log is None else Recorder(log), log_path=log, on_end=got.append)
    except RuntimeFault:
        pass
    s = got[0]
    full = len(probe.ticks["last"]) > 0 and probe.com_last is not None
    last = probe.forces["last"]
    drift = [abs(last[k][0] / last[k][1] - v[0] / v[1]) for k, v in probe.forces["first"].items() if k in last]
    return SoakResult(
        scenario=name, status=s.status, fell=s.fell, sim_time=s.sim_time,
        com_drift_mm=float(np.linalg.norm(probe.com_last - probe.com_anchor)) * 1e3 if full else None,
        force_drift_n=float(max(drift)) if drift else None,
        tick_median_growth_pct=growth(probe.ticks["first"].median(), probe.ticks["last"].median()) if full else None,
        memory_growth_pct=growth(probe.rss["first"], probe.rss["last"]) if full else None,
        log_mb=log.stat().st_size / 1e6 if log is not None and log.exists() else 0.0,
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="*", help="configs/<name>.yaml names (default: every shipped scenario)")
    parser.add_argument("--minutes", type=float, default=60.0, help="simulated minutes per scenario (default 60)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--log-dir", default=None, help="where the .rrd logs go (default: a temporary folder)")
    parser.add_argument("--no-log", action="store_true", help="run without the .rrd log")
    parser.add_argument("--json", default=None, help="also write the results here")
    parser.add_argument("--check", action="store_true", help="exit 1 when a target is missed")
    args = parser.parse_args(argv)
    if not args.minutes > 0.0:
        parser.error("--minutes must be > 0")
    names = args.scenarios or sorted(p.stem for p in (ROOT / "configs").glob("*.yaml"))
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(max_workers=args.jobs) as pool:
        log_dir = None if args.no_log else args.log_dir or tmp
        results = list(pool.map(soak_one, names, [args.minutes] * len(names), [log_dir] * len(names)))
    print(f"{'scenario':22s} {'status':28s} {'CoM mm':>7s} {'F N':>7s} {'tick %':>7s} {'mem %':>7s} {'log MB':>7s}")
    for r in results:
        print(f"{r.scenario:22s} {r.status[:28]:28s} {fmt(r.com_drift_mm, '7.2f'):>7s} {fmt(r.force_drift_n, '7.1f'):>7s} "
              f"{fmt(r.tick_median_growth_pct, '7.1f'):>7s} {fmt(r.memory_growth_pct, '7.1f'):>7s} {r.log_mb:7.1f}"
              + (f"  MISSED: {', '.join(r.misses())}" if r.misses() else ""))
    if args.json:
        Path(args.json).write_text(json.dumps([asdict(r) for r in results], indent=1, allow_nan=False) + "\n")
    return 1 if args.check and any(r.misses() for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
