"""``fsm-balance``: run scenarios, check them, write their JSON Schema, reproduce the thesis'
reduced-model demo, compare controllers, and turn run logs into reports.

Exit status: 0 normal end (or stopped by SIGINT/SIGTERM), 2 bad input (configuration errors and
unwritable output paths, before any physics: file:line or the flag, and the fix), 3 fall or
divergence, 4 a fault while running (the summary and the log are still written), 1 anything
unexpected, 130 interrupted (Ctrl-C or SIGTERM) before the run started.
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import math
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path

from fsm_balance.errors import (
    EXIT_BAD_INPUT,
    EXIT_FAULT,
    EXIT_OK,
    FsmBalanceError,
    RuntimeFault,
)

EXIT_INTERRUPTED = 130  # Ctrl-C before a run started (128 + SIGINT)


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", type=Path, help="scenario YAML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any key (dotted path; value parsed as YAML), e.g. --set solver.backend=placo")


def _seconds(text: str) -> float:
    """A positive, finite number of seconds (``--duration``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got '{text}'") from None
    if not math.isfinite(value) or value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive, finite number of seconds, got {text}")
    return value


# Subcommands with their own argument parser: ``fsm-balance compare --help`` shows compare's options.
_DELEGATED = {
    "reduced-demo": ("fsm_balance.compliance.demo", "thesis §3.2.2 on the nonlinear reduced model"),
    "compare": ("fsm_balance.control.compare", "compliant vs rigid-contact stabilizer over a ladder of pushes"),
    "report": ("fsm_balance.log.report", "thesis-style figures and a markdown summary from a .rrd log"),
}


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fsm-balance", description=__doc__.split("\n\n")[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario (panel in the browser unless --headless)")
    _add_config_args(run)
    run.add_argument("--headless", action="store_true", help="no panel; run as fast as possible")
    run.add_argument("--duration", type=_seconds, default=None, metavar="S",
                     help="simulated seconds (default: headless until the FSM ends and the scripted pushes are over, plus 3 s; with the panel, until Ctrl-C)")
    run.add_argument("--summary", type=Path, default=None, metavar="PATH", help="write the summary JSON here (on every ending; if it cannot be written at the end: <temp dir>/fsm-balance-<scenario>-<pid>.summary.json)")
    run.add_argument("--log", type=Path, default=None, metavar="PATH", help="rerun .rrd log path (default: runs/<scenario>-<time>.rrd)")
    run.add_argument("--no-log", action="store_true", help="do not write a rerun log")
    run.add_argument("--host", default=None, help="panel address (default 127.0.0.1; anything else is reachable by others)")
    run.add_argument("--port", type=int, default=8080, help="panel port (default 8080)")
    run.add_argument("--insecure", action="store_true",
                     help="with a non-loopback --host, serve the panel without its secret token (by default its URL carries ?token=...)")
    run.add_argument("--watch", action="store_true",
                     help="with the panel: reload when the scenario, a file it includes or a plugin file changes (an invalid edit is shown on the panel, the run goes on)")
    run.add_argument("--realtime", dest="realtime", action="store_true", default=None, help="pace the loop to real time (default with the panel)")
    run.add_argument("--no-realtime", dest="realtime", action="store_false", help="run as fast as possible even with the panel")

    check = sub.add_parser("check", help="validate a scenario (every robots:/control_modes: section too) without running it")
    _add_config_args(check)

    schema = sub.add_parser("schema", help="print the JSON Schema of scenario files (for yaml-language-server and editors)")
    schema.add_argument("--robot", default=None, help="enumerate this robot's surfaces, bodies and joints")
    schema.add_argument("--states-path", dest="states_paths", action="append", type=Path, default=[], metavar="DIR",
                        help="a plugin folder of states (like StatesPaths); repeatable")
    schema.add_argument("--tasks-path", dest="tasks_paths", action="append", type=Path, default=[], metavar="DIR",
                        help="a plugin folder of tasks (like TasksPaths); repeatable")
    schema.add_argument("--out", type=Path, default=None, metavar="PATH", help="write it here instead of printing it")

    for name, (_module, text) in _DELEGATED.items():
        sub.add_parser(name, help=f"{text} (see: fsm-balance {name} --help)", add_help=False)

    from fsm_balance.sweep.cli import (
        add_parsers,  # sweep and tune (heavy imports only when they run)
    )

    add_parsers(sub)
    return parser


def _cmd_check(args: argparse.Namespace) -> int:
    from fsm_balance.config.loader import describe, load_every_variant

    variants = load_every_variant(args.config, args.overrides)
    report = describe(variants.scenarios[0])
    report["variants_checked"] = [[s.module.name, s.config.simulation.control_mode] for s in variants.scenarios]
    report["not_checked"] = variants.skipped
    print(json.dumps(report, indent=2))
    return EXIT_OK


def _cmd_schema(args: argparse.Namespace) -> int:
    from fsm_balance.config.scenario_schema import scenario_schema, schema_text

    text = schema_text(scenario_schema(robot=args.robot, states_paths=args.states_paths, tasks_paths=args.tasks_paths))
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text)
        print(f"schema written to {args.out}", file=sys.stderr)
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
        insecure=args.insecure,
        watch=args.watch,
    )
    return run_scenario(options)


def _interrupt(_signum: int, _frame: object) -> None:
    raise KeyboardInterrupt


def _caused_by_interrupt(exc: BaseException) -> bool:
    """An exception raised because of a Ctrl-C / SIGTERM: Python wraps a KeyboardInterrupt raised
    inside some hooks (e.g. a dataclass field's ``__set_name__`` while a module is imported) in a
    RuntimeError whose cause is the interrupt."""
    seen: set[int] = set()
    cause: BaseException | None = exc
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


def main(argv: list[str] | None = None) -> int:
    """The program (``argv`` None: ``sys.argv``). SIGTERM outside a run ends like Ctrl-C (130);
    as the program, signals are ignored once it returns (the process is ending: no traceback)."""
    program = argv is None
    argv = sys.argv[1:] if argv is None else argv
    owner = threading.current_thread() is threading.main_thread()
    old_term = signal.signal(signal.SIGTERM, _interrupt) if owner else None
    try:
        try:
            return _main(argv)
        except (KeyboardInterrupt, Exception) as exc:  # Ctrl-C while loading (a started run handles SIGINT itself and writes its summary)
            if not _caused_by_interrupt(exc):
                raise
            print("interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
    finally:
        if owner:
            signal.signal(signal.SIGTERM, signal.SIG_IGN if program else old_term)
            if program:
                signal.signal(signal.SIGINT, signal.SIG_IGN)


def _main(argv: list[str]) -> int:
    parser = _parser()
    if argv and argv[0] in _DELEGATED:
        module = importlib.import_module(_DELEGATED[argv[0]][0])
        return _reporting(lambda: int(module.main(argv[1:])))
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    commands: dict[str, Callable[[argparse.Namespace], int]] = {
        "check": _cmd_check, "run": _cmd_run, "schema": _cmd_schema,
        "sweep": lambda a: int(a.handler(a)), "tune": lambda a: int(a.handler(a)),
    }
    if args.command not in commands:
        parser.error(f"unknown command {args.command}")
    return _reporting(lambda: commands[args.command](args))


def _reporting(call: Callable[[], int]) -> int:
    """Run a command; a fault while running exits 4, any other project error 2 (one line, no traceback)."""
    try:
        return call()
    except RuntimeFault as exc:
        print(f"error: fault while running: {exc}", file=sys.stderr)
        return EXIT_FAULT
    except FsmBalanceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
