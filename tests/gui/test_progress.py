"""``run --headless`` shows a progress bar (simulated time, real-time factor, current state) on a
terminal, and nothing of it when stderr is a pipe."""

from __future__ import annotations

import os
import pty
import subprocess
import sys

import pytest

from conftest import ROOT, SCENARIO

CMD = [sys.executable, "-m", "fsm_balance.cli", "run", str(SCENARIO), "--headless", "--no-log", "--duration", "1"]


@pytest.mark.slow
def test_bar_on_a_terminal() -> None:
    leader, follower = pty.openpty()
    proc = subprocess.Popen(CMD, cwd=ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=follower)
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(leader)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0
    screen = b"".join(chunks).decode(errors="replace")
    assert "real time" in screen and "Stand" in screen and "/ 1.0 s" in screen, screen[-2000:]
    assert b"completed" in out


@pytest.mark.slow
def test_quiet_when_stderr_is_not_a_terminal() -> None:
    proc = subprocess.run(CMD, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "real time" not in proc.stderr and "\x1b" not in proc.stderr and "\r" not in proc.stderr, proc.stderr
    assert proc.stdout.startswith("completed")
