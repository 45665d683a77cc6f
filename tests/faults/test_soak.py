"""The CI soak (issue 14 §5): benchmarks/soak.py on hand_on_table and contact_sequence, shortened
from the brief's 5 simulated minutes to 2 (CI's 15-minute budget; benchmarks/soak.py for longer)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MINUTES = 2.0  # simulated per scenario


@pytest.mark.slow
def test_short_soak_reports_and_meets_the_targets(tmp_path: Path) -> None:
    out = tmp_path / "soak.json"
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks/soak.py"), "hand_on_table", "contact_sequence",
                           "--minutes", str(MINUTES), "--log-dir", str(tmp_path), "--json", str(out)],
                          capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr
    results = {r["scenario"]: r for r in json.loads(out.read_text())}
    assert set(results) == {"hand_on_table", "contact_sequence"}
    for r in results.values():
        assert r["status"] == "completed" and not r["fell"], r
        assert r["sim_time"] == pytest.approx(MINUTES * 60.0)
        assert r["com_drift_mm"] is not None and r["memory_growth_pct"] is not None and r["log_mb"] > 0.0
