"""SIGINT/SIGTERM at any moment end ``fsm-balance run`` cleanly: exit 0 (the run started: summary
and log written, status ``stopped by ...``) or 130 (outside the run), never a traceback (README)."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import pytest
from ticking_run import ticking_command

ROOT = Path(__file__).resolve().parents[2]
HALF = str(ROOT / "configs/half_sitting.yaml")
POLL = 0.05  # [s] between checks of the child (a wait, not a measured figure)


def start(tmp_path: Path, duration: str) -> tuple[subprocess.Popen[str], Path, Path]:
    summary, log = tmp_path / "s.json", tmp_path / "run.rrd"
    proc = subprocess.Popen(ticking_command("run", HALF, "--headless", "--duration", duration, "--summary", str(summary), "--log", str(log)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, summary, log


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_while_running_stops_with_the_summary(tmp_path: Path, sig: signal.Signals) -> None:
    proc, summary, log = start(tmp_path, "600")
    assert proc.stdout is not None and [proc.stdout.readline().strip() for _ in range(2)] == ["started", "ticking"]
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    s = json.loads(summary.read_text())
    assert s["status"] == f"stopped by {sig.name}" and 0.0 < s["sim_time"] < 600.0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_storm_from_start_to_end(tmp_path: Path, sig: signal.Signals) -> None:
    """A signal every POLL seconds from the start: some arrive while loading, running and writing."""
    proc, summary, _log = start(tmp_path, "0.5")
    assert proc.stdout is not None and proc.stdout.readline().strip() == "started"
    while proc.poll() is None:
        time.sleep(POLL)
        proc.send_signal(sig)
    _out, err = proc.communicate(timeout=300)
    assert proc.returncode in (0, 130), err
    assert "Traceback" not in err
    if proc.returncode == 0:
        assert json.loads(summary.read_text())["status"]  # written whole
