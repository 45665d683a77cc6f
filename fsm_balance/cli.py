"""``fsm-balance``: run scenarios, check them, reproduce the thesis' reduced-model demo, compare
controllers, and turn run logs into reports.

Exit status: 0 normal end (or stopped by SIGINT/SIGTERM), 2 bad input (configuration errors and
unwritable output paths, before any physics: file:line or the flag, and the fix), 3 fall or
divergence, 4 a fault while running (the summary and the log are still written), 1 anything
unexpected.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from fsm_balance.errors import EXIT_BAD_INPUT, EXIT_FAULT, EXIT_OK, FsmBalanceError, RuntimeFault


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", type=Path, help="scenario YAML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any key (dotted path; value parsed as YAML), e.g. --set solver.backend=placo")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fsm-balance", description=__doc__.split("\n\n")[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario (panel in the browser unless --headless)")
    _add_config_args(run)
    run.add_argument("--headless", action="store_true", help="no panel; run as fast as possible")
    run.add_argument("--duration", type=float, default=None, metavar="S",
                     help="simulated seconds (default: headless until the FSM ends and the scripted pushes are over, plus 3 s; with the panel, until Ctrl-C)")
    run.add_argument("--summary", type=Path, default=None, metavar="PATH", help="write the summary JSON here (on every ending; if it cannot be written at the end: <temp dir>/fsm-balance-<scenario>-<pid>.summary.json)")
    run.add_argument("--log", type=Path, default=None, metavar="PATH", help="rerun .rrd log path (default: runs/<scenario>-<time>.rrd)")
    run.add_argument("--no-log", action="store_true", help="do not write a rerun log")
    run.add_argument("--host", default=None, help="panel address (default 127.0.0.1; anything else is reachable by others)")
    run.add_argument("--port", type=int, default=8080, help="panel port (default 8080)")
    run.add_argument("--realtime", dest="realtime", action="store_true", default=None, help="pace the loop to real time (default with the panel)")
    run.add_argument("--no-realtime", dest="realtime", action="store_false", help="run as fast as possible even with the panel")

    check = sub.add_parser("check", help="validate a scenario without running it")
    _add_config_args(check)

    demo = sub.add_parser("reduced-demo", help="thesis §3.2.2 on the nonlinear reduced model", add_help=False)
    demo.add_argument("args", nargs=argparse.REMAINDER)

    compare = sub.add_parser("compare", help="compliant vs rigid-contact stabilizer over a ladder of pushes")
    compare.add_argument("args", nargs=argparse.REMAINDER)

    report = sub.add_parser("report", help="thesis-style figures and a markdown summary from a .rrd log")
    report.add_argument("args", nargs=argparse.REMAINDER)
    return parser


def _cmd_check(args: argparse.Namespace) -> int:
    from fsm_balance.config.loader import describe, load_scenario

    scenario = load_scenario(args.config, args.overrides)
    print(json.dumps(describe(scenario), indent=2))
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    from fsm_balance.control.runner import RunOptions, run_scenario

    options = RunOptions(
        config=args.config,
        overrides=args.overrides,
        headless=args.headless,
        duration=args.duration,
        summary=args.summary,
        log=None if args.no_log else args.log,
        write_log=not args.no_log,
        host=args.host,
        port=args.port,
        realtime=args.realtime,
    )
    return run_scenario(options)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = _parser()
    if argv and argv[0] == "reduced-demo":
        from fsm_balance.compliance.demo import main as demo_main

        return demo_main(argv[1:])
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        if args.command == "check":
            return _cmd_check(args)
        if args.command == "run":
            return _cmd_run(args)
        if args.command == "compare":
            from fsm_balance.control.compare import main as compare_main

            return compare_main(args.args)
        if args.command == "report":
            from fsm_balance.log.report import main as report_main

            return report_main(args.args)
    except RuntimeFault as exc:
        print(f"error: fault while running: {exc}", file=sys.stderr)
        return EXIT_FAULT
    except FsmBalanceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    parser.error(f"unknown command {args.command}")
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
