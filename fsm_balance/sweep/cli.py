"""``fsm-balance sweep`` and ``fsm-balance tune``: argparse wiring.

    fsm-balance sweep CONFIG --grid KEY=V1,V2,...|lo:hi:step|log:lo:hi:n [--grid ...] [--set K=V ...]
                      [--floor rigid,pads] [--push-ladder 50:400:25 --directions x,-x,y [--search all|bisect|linear]]
                      [--duration S] [--timeout S] [--jobs N | --ray auto|ADDRESS] --out DIR
    fsm-balance tune CONFIG --param KEY=LO:HI[:log] [--param ...] --trials N --storage sqlite:///PATH
                     [--duration S] [--jobs N | --ray auto|ADDRESS] [--set K=V ...]

``add_parsers(subparsers)`` registers both on ``fsm-balance``'s sub-parsers (each sets
``handler``); ``main(argv)`` runs them alone (``python -m fsm_balance.sweep.cli sweep ...``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from fsm_balance.errors import FsmBalanceError

EXIT_OK = 0
EXIT_BAD_INPUT = 2
SAMPLERS = ("tpe", "cmaes", "random")
PARAM_FORMS = "KEY=LO:HI (uniform), KEY=LO:HI:log (log-uniform) or KEY=V1,V2,... (categorical)"


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", type=Path, help="scenario YAML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any key for every run (as fsm-balance run)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated seconds per run (default: as fsm-balance run --headless; with a push ladder, "
                        "the push time + its duration + --tail)")
    p.add_argument("--timeout", type=float, default=None, metavar="S", help="wall-clock limit per run [s]: a slower run is an error row")
    p.add_argument("--jobs", type=int, default=None, metavar="N", help="parallel local processes (default: the core count)")
    p.add_argument("--ray", default=None, metavar="auto|ADDRESS",
                   help="run on Ray: auto (join this machine's cluster or start one) or HOST:PORT of a head node")


def _sweep(args: argparse.Namespace) -> int:
    from fsm_balance.sweep.command import main_sweep  # the heavy imports only when the command runs

    return main_sweep(args)


def _tune(args: argparse.Namespace) -> int:
    from fsm_balance.sweep.tune import main_tune

    return main_tune(args)


def _tune_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--param", action="append", default=[], required=True, metavar="KEY=RANGE", help=PARAM_FORMS)
    p.add_argument("--trials", type=int, required=True, metavar="N", help="total finished trials of the study")
    p.add_argument("--storage", required=True, metavar="URL", help="Optuna RDB storage, e.g. sqlite:///tune.db")
    p.add_argument("--study", default=None, metavar="NAME", help="study name (default: tune-<config stem>)")
    p.add_argument("--sampler", choices=SAMPLERS, default="tpe", help="tpe (default), cmaes (continuous spaces only), random")
    p.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    p.add_argument("--scenario", action="append", default=[], type=Path, metavar="CONFIG", help="another scenario scored with CONFIG")
    p.add_argument("--modes", default=None, metavar="M1,M2", help="control modes scored together, e.g. position,torque")
    p.add_argument("--mode-weight", action="append", default=[], metavar="MODE=W", help="weight of a mode's score (default 1)")
    p.add_argument("--weights", default=None, metavar="JSON", help="score weights, e.g. '{\"fric\": 20}' (default: fsm_balance/sweep/score.py WEIGHTS)")
    p.add_argument("--best", type=Path, default=None, metavar="PATH", help="write the best trial's YAML snippet here")


def add_parsers(sub: Any) -> None:
    """Register ``sweep`` and ``tune`` on an ``add_subparsers()`` object."""
    sweep = sub.add_parser("sweep", help="run a scenario over a grid of --set values (and push ladders); rows and figures")
    _common(sweep)
    sweep.add_argument("--grid", action="append", default=[], metavar="KEY=VALUES",
                       help="an axis: KEY=V1,V2,... | KEY=lo:hi:step | KEY=log:lo:hi:n (repeat for more axes, crossed)")
    sweep.add_argument("--floor", default=None, metavar="rigid,pads",
                       help="an axis of floors (as fsm-balance compare: pads keep the scenario's gains, else 2e4,500,1500,7)")
    sweep.add_argument("--out", type=Path, required=True, metavar="DIR", help="DIR/rows.jsonl and DIR/*.png")
    sweep.add_argument("--push-ladder", default=None, metavar="LADDER",
                       help="replace the scripted pushes by one push per rung [N]: start:stop:step or a comma list")
    sweep.add_argument("--directions", default="x", help="push directions for --push-ladder, world axes (default x)")
    sweep.add_argument("--search", choices=("all", "bisect", "linear"), default="bisect",
                       help="walk of each ladder: every rung, bisection of the survival limit (default), or climb to the first failure")
    sweep.add_argument("--criterion", choices=("contact", "fall"), default="contact",
                       help="survived: contact = no fall, soles loaded, CoPs inside (default); fall = no fall")
    sweep.add_argument("--body", default=None, help="pushed body (default: the robot module's torso_body)")
    sweep.add_argument("--push-at", type=float, default=None, metavar="S", help="push time [s] (default: the scenario's first push, else 3)")
    sweep.add_argument("--push-duration", type=float, default=0.1, metavar="S", help="push duration [s] (default 0.1)")
    sweep.add_argument("--tail", type=float, default=3.0, metavar="S", help="simulated time after a ladder's push [s] (default 3)")
    sweep.add_argument("--metric", default=None, help="figure metric (default com_error_max; push_limit for bisected ladders)")
    sweep.add_argument("--retry-errors", action="store_true", help="re-run the rows of DIR that failed")
    sweep.set_defaults(handler=_sweep)

    t = sub.add_parser("tune", help="search --set values for the lowest score with Optuna (SQLite study: stop, resume, share)")
    _common(t)
    _tune_arguments(t)
    t.set_defaults(handler=_tune)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="fsm-balance", description="sweeps and tuning")
    add_parsers(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return int(args.handler(args))
    except FsmBalanceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
