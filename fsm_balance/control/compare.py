"""``fsm-balance compare``: the same scenario with each balance controller over a ladder of pushes.

For every controller × floor × push direction, the scenario's scripted perturbations are replaced
by one push of ``magnitude`` newtons along the direction at the torso body (``--body``, default
the robot module's ``torso_body``) for ``--push-duration`` seconds at ``--push-at`` (default:
the scenario's first scripted push, else 3 s), and the run goes on for ``--tail`` seconds after
the push, headless and without a log. A controller is selected by overriding the base of the
selector state (``--selector``, default ``Balance``): ``states.Balance.base=<controller>``. The
floor is set with ``environment.floor.type``; the pads take the scenario's own pad gains when
the scenario stands on pads, else ``--pads``.

A push is **survived** when the simulator reports no fall or divergence, and every sole of the
controller's contact set stays loaded (f_z ≥ the metrics' 5 N) with its CoP strictly inside the
sole rectangle (CoP margin > 0) from the metrics' settle time (1 s) to the end of the run.
Survival is assumed monotonic in the magnitude: the ladder is bisected (``--search bisect``,
about log2(n) runs per case) or climbed with an early stop at the first failure
(``--search linear``). The table reports, per case, the largest rung survived, the smallest
failed one, and the CoM error max [mm], friction ratio max and CoP margin min [mm] of the run
at the largest survived push.

    fsm-balance compare configs/compliant_standing.yaml --controllers Compliant,Rigid \
        --directions x,-x,y --ladder 50:400:25 --floor rigid,pads --jobs 2 --json out.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from fsm_balance.config.loader import Scenario, load_scenario
from fsm_balance.control.loop import run_headless
from fsm_balance.control.summary import strict_json
from fsm_balance.errors import EXIT_OK, ConfigError, Mark

DEFAULT_PUSH_AT = 3.0  # [s] when the scenario scripts no push
DEFAULT_PADS = (2.0e4, 500.0, 1500.0, 7.0)  # [N/m, N.s/m, N.m/rad, N.m.s/rad] configs/compliant_standing.yaml
PAD_KEYS = ("linear_stiffness", "linear_damping", "angular_stiffness", "angular_damping")
CRITERIA = {
    "contact": ("survived = no fall/divergence, every sole loaded (fz >= 5 N) and its CoP inside the sole "
                "(margin > 0) from t = 1 s to the end of the run"),
    "fall": "survived = no fall/divergence until the end of the run (soles may tip or lift)",
}


@dataclass(frozen=True)
class Case:
    """One controller × floor × direction, and how to run its pushes."""

    config: str
    overrides: tuple[str, ...]  # the user's --set, then controller and floor
    controller: str
    floor: str
    direction: str
    unit: tuple[float, float, float]
    body: str
    push_at: float  # [s]
    push_duration: float  # [s]
    tail: float  # [s]
    ladder: tuple[float, ...]  # [N], ascending
    search: str
    criterion: str = "contact"


@dataclass
class RunResult:
    magnitude: float  # [N]
    survived: bool
    fell: bool
    status: str
    sim_time: float  # [s]
    com_error_max: float | None  # [m]
    com_error_final: float | None  # [m]
    friction_ratio_max: float | None
    cop_margin_min: float | None  # [m]
    lifted_ticks: int
    qp_failures: int
    wall_time: float  # [s]


@dataclass
class CaseResult:
    controller: str
    floor: str
    direction: str
    max_survived: float | None  # [N]; None: not even the lowest rung
    min_failed: float | None  # [N]; None: the highest rung survived
    runs: list[RunResult] = field(default_factory=list)

    def best(self) -> RunResult | None:
        """The run at the largest survived push."""
        return next((r for r in self.runs if r.magnitude == self.max_survived and r.survived), None)


# -- parsing --------------------------------------------------------------------------------
def parse_ladder(text: str) -> tuple[float, ...]:
    """``50:400:25`` (start:stop:step, stop included) or ``50,100,200`` [N], ascending."""
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0]:
                raise ValueError
            start, stop, step = parts
            values = list(np.arange(start, stop + 0.5 * step, step))
        else:
            values = [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise ConfigError(f"expected start:stop:step (step > 0, stop >= start) or a comma list of newtons, got '{text}'",
                          mark=Mark("--ladder", 0)) from None
    if not values or any(v <= 0 or not math.isfinite(v) for v in values):
        raise ConfigError(f"magnitudes must be positive, got '{text}'", mark=Mark("--ladder", 0))
    return tuple(sorted({round(v, 9) for v in values}))


def parse_direction(text: str) -> tuple[float, float, float]:
    """``x``, ``-x``, ``+y``, ``z``, ... → the unit vector of that world axis."""
    t = text.strip().lower()
    axes = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
    sign = -1.0 if t.startswith("-") else 1.0
    name = t.lstrip("+-")
    if name in axes:
        return tuple(sign * c for c in axes[name])  # type: ignore[return-value]
    raise ConfigError(f"unknown direction '{text}' (use x, -x, y, -y, z, -z)", mark=Mark("--directions", 0))


def _names(text: str, option: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ConfigError("give at least one name", mark=Mark(option, 0))
    return names


def floor_overrides(scenario: Scenario, floor: str, pads: tuple[float, ...] | None) -> list[str]:
    """``--set`` assignments turning the scenario's floor into ``rigid`` or ``pads``."""
    current = scenario.config.environment.floor
    if floor == "rigid":
        return ["environment.floor.type=rigid", *(f"environment.floor.{k}=" for k in PAD_KEYS)]
    if floor == "pads":
        if pads is None and current.type == "pads":
            return ["environment.floor.type=pads"]
        gains = pads if pads is not None else DEFAULT_PADS
        return ["environment.floor.type=pads", *(f"environment.floor.{k}={v!r}" for k, v in zip(PAD_KEYS, gains))]
    raise ConfigError(f"unknown floor '{floor}' (rigid or pads)", mark=Mark("--floor", 0))


def push_override(body: str, force: Sequence[float], at: float, duration: float) -> str:
    f = ", ".join(f"{float(v):.6g}" for v in force)
    return f"perturbations=[{{at: {at:.6g}, body: {body}, force: [{f}], duration: {duration:.6g}}}]"


# -- running --------------------------------------------------------------------------------
def run_push(case: Case, magnitude: float) -> RunResult:
    """One headless run of ``case`` with a push of ``magnitude`` [N]; stops at a fall."""
    force = [magnitude * c for c in case.unit]
    overrides = [*case.overrides, push_override(case.body, force, case.push_at, case.push_duration)]
    scenario = load_scenario(case.config, overrides)
    wall0 = time.perf_counter()
    s = run_headless(scenario, until=case.push_at + case.push_duration + case.tail)
    wall = time.perf_counter() - wall0
    lifted = s.lifted_ticks
    margin = s.cop_margin_min
    survived = not s.fell
    if case.criterion == "contact":
        survived = survived and margin is not None and margin > 0.0 and lifted == 0
    fr = math.inf if s.friction_ratio_unbounded else s.friction_ratio_max
    return RunResult(magnitude, survived, s.fell, s.status, s.sim_time, s.com_error_max, s.com_error_final, fr, margin,
                     lifted, s.qp_failures, wall)


def run_case(case: Case) -> CaseResult:
    """The largest survived rung of ``case``'s ladder (bisection or linear climb)."""
    result = CaseResult(case.controller, case.floor, case.direction, None, None)
    ladder = case.ladder
    cache: dict[int, RunResult] = {}

    def outcome(i: int) -> bool:
        if i not in cache:
            cache[i] = run_push(case, ladder[i])
            result.runs.append(cache[i])
        return cache[i].survived

    from fsm_balance.sweep.search import drive, ladder_search  # the sweep's walk (it imports this module)

    drive(ladder_search(len(ladder), case.search), outcome)
    survived = [i for i, r in cache.items() if r.survived]
    failed = [i for i, r in cache.items() if not r.survived]
    result.max_survived = ladder[max(survived)] if survived else None
    result.min_failed = ladder[min(failed)] if failed else None
    result.runs.sort(key=lambda r: r.magnitude)
    return result


# -- output ---------------------------------------------------------------------------------
def _fmt(value: float | None, scale: float = 1.0, digits: int = 1) -> str:
    if value is None:
        return "-"
    if not math.isfinite(value):
        return "inf"
    return f"{value * scale:.{digits}f}"


def format_table(results: list[CaseResult], cases: list[Case]) -> str:
    """The comparison table (plain text, one row per controller × floor × direction)."""
    c0 = cases[0]
    lines = [
        f"push: {c0.body}, {c0.push_duration:g} s at t = {c0.push_at:g} s, run to t = {c0.push_at + c0.push_duration + c0.tail:g} s; "
        f"ladder {c0.ladder[0]:g}..{c0.ladder[-1]:g} N ({len(c0.ladder)} rungs, {c0.search} search)",
        f"criterion: {CRITERIA[c0.criterion]}",
        "metrics (CoM error, friction, CoP margin) are those of the run at the largest survived push",
        "",
    ]
    header = ("controller", "floor", "dir", "survived [N]", "failed [N]", "CoM err max [mm]", "friction max", "CoP margin min [mm]", "runs")
    rows = []
    for r in results:
        best = r.best()
        survived = _fmt(r.max_survived, digits=0) if r.max_survived is not None else f"< {c0.ladder[0]:g}"
        failed = _fmt(r.min_failed, digits=0) if r.min_failed is not None else f"> {c0.ladder[-1]:g}"
        rows.append((r.controller, r.floor, r.direction, survived, failed,
                     _fmt(best.com_error_max if best else None, 1e3), _fmt(best.friction_ratio_max if best else None, digits=3),
                     _fmt(best.cop_margin_min if best else None, 1e3), str(len(r.runs))))
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(header)]
    lines.append("  ".join(h.ljust(w) for h, w in zip(header, widths)))
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in rows]
    return "\n".join(lines)


# -- CLI ------------------------------------------------------------------------------------
def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fsm-balance compare", description=__doc__.split("\n\n")[0])
    p.add_argument("config", type=Path, help="scenario YAML defining the controllers as states and the selector state")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override any key (as fsm-balance run)")
    p.add_argument("--controllers", default="Compliant,Rigid", help="states to put under the selector (default Compliant,Rigid)")
    p.add_argument("--selector", default="Balance", help="the state whose base selects the controller (default Balance)")
    p.add_argument("--directions", default="x,-x,y", help="push directions, world axes (default x,-x,y)")
    p.add_argument("--ladder", default="50:400:25", help="push magnitudes [N]: start:stop:step or a comma list (default 50:400:25)")
    p.add_argument("--floor", default="rigid,pads", help="floors: rigid and/or pads (default rigid,pads)")
    p.add_argument("--pads", default=None, metavar="KL,DL,KA,DA",
                   help="pad gains [N/m, N.s/m, N.m/rad, N.m.s/rad] (default: the scenario's pads, else 2e4,500,1500,7)")
    p.add_argument("--body", default=None, help="pushed body (default: the robot module's torso_body)")
    p.add_argument("--push-at", type=float, default=None, metavar="S", help="push time [s] (default: the scenario's first push, else 3)")
    p.add_argument("--push-duration", type=float, default=0.1, metavar="S", help="push duration [s] (default 0.1)")
    p.add_argument("--tail", type=float, default=3.0, metavar="S", help="simulated time after the push [s] (default 3)")
    p.add_argument("--search", choices=("bisect", "linear"), default="bisect", help="ladder search (default bisect)")
    p.add_argument("--criterion", choices=tuple(CRITERIA), default="contact",
                   help="contact: no fall, soles loaded, CoPs inside (default); fall: no fall only")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="parallel processes (default 1)")
    p.add_argument("--ray", default=None, metavar="auto|ADDRESS", help="run the cases on Ray (as fsm-balance sweep --ray)")
    p.add_argument("--json", type=Path, default=None, metavar="PATH", help="write every run's numbers here")
    return p


def build_cases(args: argparse.Namespace) -> list[Case]:
    """Validate the arguments and every controller × floor configuration (before any physics)."""
    base = load_scenario(args.config, args.overrides)
    controllers = _names(args.controllers, "--controllers")
    floors = _names(args.floor, "--floor")
    directions = _names(args.directions, "--directions")
    if args.selector not in base.library.defs:
        raise ConfigError(f"the scenario has no state '{args.selector}' (states: {', '.join(sorted(base.library.defs))})",
                          mark=Mark("--selector", 0))
    for c in controllers:
        if c not in base.library:
            raise ConfigError(f"the scenario has no state '{c}' (states: {', '.join(base.library.names())})",
                              mark=Mark("--controllers", 0))
    pads = None
    if args.pads is not None:
        try:
            pads = tuple(float(v) for v in args.pads.split(","))
        except ValueError:
            pads = ()
        if len(pads) != 4 or any(v < 0 for v in pads):
            raise ConfigError(f"expected four non-negative gains KL,DL,KA,DA, got '{args.pads}'", mark=Mark("--pads", 0))
    if not args.push_duration > 0 or not args.tail > 0:
        raise ConfigError("--push-duration and --tail must be > 0", mark=Mark("compare", 0))
    if args.jobs < 1:
        raise ConfigError("must be >= 1", mark=Mark("--jobs", 0))
    ladder = parse_ladder(args.ladder)
    units = {d: parse_direction(d) for d in directions}
    body = args.body or base.module.config.torso_body
    if not body:
        raise ConfigError("the robot module names no torso_body; give the pushed body", mark=Mark("--body", 0))
    scripted = base.config.perturbations
    push_at = args.push_at if args.push_at is not None else (scripted[0].at if scripted else DEFAULT_PUSH_AT)
    cases = []
    for controller in controllers:
        for floor in floors:
            overrides = (*args.overrides, f"states.{args.selector}.base={controller}", *floor_overrides(base, floor, pads))
            load_scenario(args.config, [*overrides, push_override(body, (1.0, 0.0, 0.0), push_at, args.push_duration)])
            for d in directions:
                cases.append(Case(str(args.config), overrides, controller, floor, d, units[d], body, float(push_at),
                                  float(args.push_duration), float(args.tail), ladder, args.search, args.criterion))
    return cases


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    cases = build_cases(args)
    wall0 = time.perf_counter()
    results: list[CaseResult | None] = [None] * len(cases)

    def done(i: int, r: CaseResult) -> None:
        results[i] = r
        finished = sum(x is not None for x in results)
        best = f"{r.max_survived:g} N" if r.max_survived is not None else f"< {cases[i].ladder[0]:g} N"
        print(f"[{finished}/{len(cases)}] {r.controller} {r.floor} {r.direction}: survived {best} ({len(r.runs)} runs, "
              f"{time.perf_counter() - wall0:.0f} s)", file=sys.stderr, flush=True)

    from fsm_balance.sweep.executors import make_executor
    from fsm_balance.sweep.schedule import Progress

    executor = make_executor(min(args.jobs, len(cases)), args.ray)
    progress = Progress(len(cases), "cases")  # cases done / to do, on a terminal only
    try:
        for i, c in enumerate(cases):
            executor.submit(run_case, c, i)
        with progress.shown():
            while executor.pending():
                done(*executor.next_done())
                progress.advance()
    finally:
        executor.close()
    wall = time.perf_counter() - wall0
    finished = [r for r in results if r is not None]
    print(format_table(finished, cases))
    print(f"\n{sum(len(r.runs) for r in finished)} runs in {wall:.1f} s wall")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {"config": str(args.config), "overrides": list(args.overrides), "criterion": CRITERIA[args.criterion],
                   "push": {"body": cases[0].body, "at": cases[0].push_at, "duration": cases[0].push_duration, "tail": cases[0].tail},
                   "ladder": list(cases[0].ladder), "search": args.search,
                   "cases": [{**{k: v for k, v in asdict(r).items() if k != "runs"}, "runs": [asdict(x) for x in r.runs]} for r in finished]}
        args.json.write_text(json.dumps(strict_json(payload), indent=2, allow_nan=False) + "\n")
    return EXIT_OK

