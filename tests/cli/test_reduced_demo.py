"""`fsm-balance reduced-demo --json`: thesis §3.2.2 on the nonlinear reduced model via the CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def test_reduced_demo_json_and_figures(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "fsm_balance.cli", "reduced-demo", "--json", "--duration", "8", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    w0, w75 = data["runs"]["W=0"], data["runs"]["W=0.75"]
    assert w75["contact2_force_error_N"] < w0["contact2_force_error_N"]  # force feedback removes the steady force error
    assert w75["contact2_moment_error_Nm"] < w0["contact2_moment_error_Nm"]
    assert w0["com_error_final_m"] < 0.005 and w75["com_error_final_m"] < 0.005
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) == 4, pngs
