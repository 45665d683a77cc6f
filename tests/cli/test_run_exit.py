"""`fsm-balance run` ends cleanly: exit 3 and a summary on a fall; SIGTERM still writes the summary."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from ticking_run import ticking_command

ROOT = Path(__file__).resolve().parents[2]
HALF = str(ROOT / "configs/half_sitting.yaml")


def test_fall_exits_3_with_a_summary(tmp_path: Path) -> None:
    summary = tmp_path / "s.json"
    proc = subprocess.run(
        [sys.executable, "-m", "fsm_balance.cli", "run", HALF, "--headless", "--duration", "6", "--summary", str(summary), "--no-log",
         "--set", "perturbations=[{at: 1.0, body: WAIST_R_S, force: [-600, 0, 0], duration: 0.2}]"],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 3, proc.stderr
    s = json.loads(summary.read_text())
    assert s["fell"] is True and s["status"].startswith("fell") and s["sim_time"] < 6.0
    assert s["pushes"] == 1


def test_sigterm_ends_cleanly_and_writes_the_summary(tmp_path: Path) -> None:
    summary = tmp_path / "s.json"
    proc = subprocess.Popen(
        ticking_command("run", HALF, "--headless", "--realtime", "--duration", "60", "--summary", str(summary), "--no-log"),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    assert proc.stdout is not None and [proc.stdout.readline().strip() for _ in range(2)] == ["started", "ticking"]
    time.sleep(2.0)  # the run is going: a couple of real-time seconds of it
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    s = json.loads(summary.read_text())
    assert s["status"] == "stopped by SIGTERM"
    assert 0.0 < s["sim_time"] < 60.0 and s["fell"] is False


def test_interrupt_wrapped_by_an_import_hook_exits_130(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """A signal during an import can surface as a RuntimeError caused by the KeyboardInterrupt (Python
    wraps exceptions of a dataclass field's __set_name__): still 130 and one line, no traceback."""
    from fsm_balance import cli

    def interrupted_import(_argv: list[str]) -> int:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise RuntimeError("Error calling __set_name__ on 'Field' instance") from exc

    monkeypatch.setattr(cli, "_main", interrupted_import)
    assert cli.main([]) == 130
    assert capsys.readouterr().err.strip() == "interrupted"

    def broken(_argv: list[str]) -> int:
        raise RuntimeError("a real bug")

    monkeypatch.setattr(cli, "_main", broken)
    with pytest.raises(RuntimeError, match="a real bug"):
        cli.main([])
