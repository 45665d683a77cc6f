"""``fsm-balance`` as a child process that says when its run is going, for the tests that signal a
run: it prints "started" once in Python (a signal before that kills the interpreter before any
code of ours runs) and "ticking" at its 10th tick. Waiting for these lines, not for a guessed
import time, keeps such a test right on a loaded machine (parallel test workers)."""

from __future__ import annotations

import sys

TICKING = """
import sys
from fsm_balance.cli import main
from fsm_balance.control import loop
real_tick = loop.tick
def tick(ctl):
    real_tick(ctl)
    if ctl.ticks == 10:
        print("ticking", flush=True)
loop.tick = tick
print("started", flush=True)
sys.exit(main())
"""


def ticking_command(*args: str) -> list[str]:
    """The command line of ``fsm-balance ARGS...`` with the two progress lines on stdout."""
    return [sys.executable, "-c", TICKING, *args]
