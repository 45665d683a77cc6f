"""The README's first run: JVRC-1 stands 10 s in half-sitting, real MuJoCo, both QP backends."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["native", "placo"])
def test_half_sitting_stands_still(tmp_path: Path, backend: str) -> None:
    summary = tmp_path / "out.json"
    proc = subprocess.run(
        [sys.executable, "-m", "fsm_balance.cli", "run", str(ROOT / "configs/half_sitting.yaml"), "--headless",
         "--duration", "10", "--summary", str(summary), "--no-log", "--set", f"solver.backend={backend}"],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    s = json.loads(summary.read_text())
    assert s["fell"] is False and s["status"] == "completed"
    assert s["sim_time"] == pytest.approx(10.0)
    assert s["backend"] == backend
    assert s["qp_failures"] == 0
    assert s["com_drift_max"] < 0.002  # [m] horizontal drift of the measured CoM after the first second
    assert s["com_error_max"] < 0.005  # [m] from the HalfSitting CoM target (servo sag included)
    assert s["states_visited"] == ["Stand"]
    for foot in ("LeftFoot", "RightFoot"):
        c = s["contacts"][foot]
        assert c["cop_margin_min"] > 0.02 and c["lifted_ticks"] == 0
        assert 250.0 < c["normal_force_mean"] < 360.0  # about half of 612 N each
