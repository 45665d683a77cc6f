"""The CI soak (issue 14 §5): benchmarks/soak.py on hand_on_table and contact_sequence, both cores,
shortened from the brief's 5 simulated minutes to 2.5 (CI's 15-minute budget; benchmarks/soak.py
runs the hour). 2.5 minutes is past hand_on_table's former fall at 120-126 s of simulated time
(MuJoCo's soft-contact creep walked the palm to its edge while standing still; the scenario now
sets ``simulation.noslip_iterations``: issue #9)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
MINUTES = 2.5  # simulated per scenario


@pytest.fixture(scope="module")
def soak(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, Any]]:
    tmp = tmp_path_factory.mktemp("soak")
    out = tmp / "soak.json"
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks/soak.py"), "hand_on_table", "contact_sequence",
                           "--minutes", str(MINUTES), "--log-dir", str(tmp), "--json", str(out)],
                          capture_output=True, text=True, timeout=1800)
    assert out.is_file(), proc.stderr
    return {r["scenario"]: r for r in json.loads(out.read_text())}


def _stands(r: dict[str, Any]) -> None:
    assert r["status"] == "completed" and not r["fell"], r
    assert r["sim_time"] == pytest.approx(MINUTES * 60.0)
    assert r["com_drift_mm"] is not None and r["memory_growth_pct"] is not None and r["log_mb"] > 0.0


@pytest.mark.slow
def test_contact_sequence_soak(soak: dict[str, dict[str, Any]]) -> None:
    _stands(soak["contact_sequence"])


@pytest.mark.slow
def test_hand_on_table_soak(soak: dict[str, dict[str, Any]]) -> None:
    _stands(soak["hand_on_table"])
