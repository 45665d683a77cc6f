"""``fsm-balance sweep``: validate, plan, run on the executor into DIR/rows.jsonl, print the
table, draw DIR/*.png.

Figures: a robustness map of the metric over the varying numeric axis with the most levels (one
line per combination of the others), and a heat map over the two axes with the most levels.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fsm_balance.config.loader import Scenario, load_scenario
from fsm_balance.control.compare import DEFAULT_PUSH_AT, floor_overrides
from fsm_balance.errors import ConfigError, Mark
from fsm_balance.sweep.executors import make_executor
from fsm_balance.sweep.figures import file_name, heat_map, robustness_map
from fsm_balance.sweep.grid import Axis, Level, parse_grid
from fsm_balance.sweep.metrics import SCALARS
from fsm_balance.sweep.plan import Plan, format_records
from fsm_balance.sweep.schedule import run_jobs
from fsm_balance.sweep.search import parse_ladders
from fsm_balance.sweep.store import Store

EXIT_OK = 0
EXIT_INTERRUPTED = 130


def build_plan(args: argparse.Namespace) -> Plan:
    """Check the scenario with the common ``--set`` and parse the axes (before any physics)."""
    base = load_scenario(args.config, args.overrides)
    axes = tuple(parse_grid(g) for g in args.grid)
    if args.floor is not None:
        axes = (*axes, floor_axis(base, args.floor))
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise ConfigError("each key may be swept by one --grid only", mark=Mark("--grid", 0))
    ladders = ()
    duration = args.duration
    if args.push_ladder is not None:
        body = args.body or base.module.config.torso_body
        scripted = base.config.perturbations
        at = args.push_at if args.push_at is not None else (scripted[0].at if scripted else DEFAULT_PUSH_AT)
        if not args.push_duration > 0 or not args.tail > 0:
            raise ConfigError("--push-duration and --tail must be > 0", mark=Mark("--push-ladder", 0))
        ladders = tuple(parse_ladders(args.directions, args.push_ladder, body, float(at), args.push_duration, args.search))
        if duration is None:
            duration = float(at) + args.push_duration + args.tail
    if args.timeout is not None and not args.timeout > 0:
        raise ConfigError("must be > 0", mark=Mark("--timeout", 0))
    if args.metric is not None and args.metric not in (*SCALARS, "push_limit"):
        raise ConfigError(f"unknown metric '{args.metric}' ({', '.join((*SCALARS, 'push_limit'))})", mark=Mark("--metric", 0))
    return Plan(str(args.config), tuple(args.overrides), duration, args.timeout, axes, ladders, args.criterion)


def floor_axis(base: Scenario, floors: str) -> Axis:
    """``--floor rigid,pads``: one level per floor, each its ``compare`` floor overrides (the pads
    take the scenario's own gains when it stands on pads, else compare's defaults)."""
    names = [f.strip() for f in floors.split(",") if f.strip()]
    if not names:
        raise ConfigError("give rigid and/or pads", mark=Mark("--floor", 0))
    return Axis("floor", tuple(Level(f, tuple(floor_overrides(base, f, None))) for f in names))


def draw(plan: Plan, records: list[dict], out: Path, metric: str) -> list[Path]:
    """The figures of a finished sweep (see the module docstring)."""
    axes = plan.figure_axes()
    paths = []
    numeric = [a for a in axes if a.numeric()]
    if numeric or axes:
        x: Axis = max(numeric or axes, key=lambda a: len(a.levels))  # the finest axis (the first of equals)
        paths.append(robustness_map(records, axes, x, metric, out / file_name("map", x.name)))
    if len(axes) >= 2:
        finest = sorted(sorted(axes, key=lambda a: -len(a.levels))[:2], key=axes.index)
        paths.append(heat_map(records, finest[0], finest[1], metric, out / file_name("heat", finest[0].name, finest[1].name)))
    return paths


def main_sweep(args: argparse.Namespace) -> int:
    plan = build_plan(args)
    executor = make_executor(args.jobs, args.ray)
    store = Store(args.out, retry_errors=args.retry_errors)
    jobs, expected = plan.jobs()
    print(f"sweep: {len(plan.cases())} cases, about {expected} runs, {executor.workers} workers -> {store.path}", file=sys.stderr)
    try:
        rows = run_jobs(jobs, executor, store, expected)
    except KeyboardInterrupt:
        print(f"interrupted: the finished rows are kept in {store.path}; run the same command again to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        executor.close()
    records = plan.records(rows)
    limits = bool(plan.ladders) and plan.ladders[0].search != "all"
    print(format_records(records, plan.table_axes(), limits))
    metric = args.metric or ("push_limit" if limits else "com_error_max")
    for path in draw(plan, records, args.out, metric):
        print(f"figure: {path}")
    failed = sum(1 for r in rows for x in r if "error" in x)
    print(f"{sum(len(r) for r in rows)} rows in {store.path}" + (f", {failed} with an error" if failed else ""))
    return EXIT_OK
