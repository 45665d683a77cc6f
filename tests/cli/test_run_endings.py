"""Every ending of `fsm-balance run` has its exit status and a strict summary: a fault while running
exits 4 with the summary and the log written; unwritable outputs exit 2 before any physics; a
summary that cannot be written at the end goes to the fallback path."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path
from typing import Any

import pytest

from fsm_balance.control.runner import fallback_summary_path, write_summary
from fsm_balance.control.summary import ContactSummary, RunSummary

ROOT = Path(__file__).resolve().parents[2]
HALF = str(ROOT / "configs/half_sitting.yaml")

PROBE = textwrap.dedent("""
    import sys
    from fsm_balance.cli import main
    rc = main(sys.argv[1:])
    print("MUJOCO_IMPORTED" if "mujoco" in sys.modules else "MUJOCO_NOT_IMPORTED")
    sys.exit(rc)
""")

BROKEN_STATE = '''
from fsm_balance.errors import ConfigError
from fsm_balance.fsm.state import State


class Broken(State):
    """Runs, then raises a configuration error after 0.1 s (a bug a state only meets while running)."""

    def start(self, ctl):
        self.elapsed = 0.0

    def run(self, ctl):
        self.elapsed += ctl.dt
        if self.elapsed > 0.1:
            raise ConfigError("Broken: the table moved")
        return False


STATES = {"Broken": Broken}
'''

BROKEN_SCENARIO = """\
robot: jvrc1
StatesPaths: [plugins]
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Stand:
    base: HalfSitting
  Run:
    base: Parallel
    states: [Stand, Broken]
init: Run
"""


def strict_load(text: str) -> Any:
    """json.loads that refuses NaN and Infinity (what most JSON parsers do)."""
    def refuse(name: str) -> None:
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def run_cli(*args: str, probe: bool = False) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-c", PROBE, *args] if probe else [sys.executable, "-m", "fsm_balance.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_fall_summary_is_strict_json(tmp_path: Path) -> None:
    summary = tmp_path / "s.json"
    proc = run_cli("run", HALF, "--headless", "--duration", "6", "--summary", str(summary), "--no-log",
                   "--set", "perturbations=[{at: 1.0, body: WAIST_R_S, force: [-600, 0, 0], duration: 0.2}]")
    assert proc.returncode == 3, proc.stderr
    s = strict_load(summary.read_text())
    assert s["fell"] is True
    lifted = [c for c in s["contacts"].values() if c["lifted_ticks"] > 0]
    assert lifted and all(c["friction_ratio_max"] is None for c in lifted)  # unbounded while lifted: null, not Infinity


def test_runtime_fault_exits_4_with_summary_and_log(tmp_path: Path) -> None:
    (tmp_path / "plugins").mkdir()
    (tmp_path / "plugins" / "broken.py").write_text(BROKEN_STATE)
    cfg = tmp_path / "broken.yaml"
    cfg.write_text(BROKEN_SCENARIO)
    summary, rrd = tmp_path / "s.json", tmp_path / "run.rrd"
    check = run_cli("check", str(cfg))
    assert check.returncode == 0, check.stderr
    proc = run_cli("run", str(cfg), "--headless", "--duration", "2", "--summary", str(summary), "--log", str(rrd))
    assert proc.returncode == 4, proc.stderr
    assert "fault while running" in proc.stderr and "the table moved" in proc.stderr
    assert "Traceback" not in proc.stderr and "bad input" not in proc.stderr
    s = strict_load(summary.read_text())
    assert s["status"].startswith("fault:") and "the table moved" in s["status"]
    assert 0.05 < s["sim_time"] < 1.0 and s["fell"] is False  # ended at the fault, not at --duration
    assert s["log"] == str(rrd)

    from fsm_balance.log.reader import RunLog

    assert RunLog(rrd).summary["status"] == s["status"]


@pytest.mark.parametrize("flag", ["--summary", "--log"])
@pytest.mark.parametrize("where", ["directory", "under_a_file"])
def test_unwritable_output_exits_2_before_physics(tmp_path: Path, flag: str, where: str) -> None:
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder\n")
    path = tmp_path if where == "directory" else blocker / "out.json"
    proc = run_cli("run", HALF, "--headless", "--duration", "1", flag, str(path), probe=True)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith(f"error: {flag}:") and str(path) in proc.stderr
    assert "Traceback" not in proc.stderr
    assert "MUJOCO_NOT_IMPORTED" in proc.stdout


def _summary(**changes: Any) -> RunSummary:
    fields: dict[str, Any] = dict(
        scenario="s.yaml", overrides=(), robot="jvrc1", control_mode="position", backend="native", fell=True,
        status="fell", sim_time=1.0, final_state="Stand", fsm_complete=False, states_visited=("Stand",),
        com_error_max=None, com_error_final=None, com_drift_max=None,
        contacts={"LeftFoot": ContactSummary(-0.05, float("inf"), float("nan"), 10.0, 3, 0, 100)},
        cop_margin_min=-0.05, friction_ratio_max=None, friction_ratio_unbounded=True, qp_failures=0, pushes=(),
        push_recovery=(), timing={"realtime_factor": float("inf")}, log=None, extra={"gain": float("-inf")},
    )
    fields.update(changes)
    return RunSummary(**fields)


def test_non_finite_floats_become_null() -> None:
    s = strict_load(_summary().dumps())
    assert s["contacts"]["LeftFoot"]["friction_ratio_max"] is None and s["contacts"]["LeftFoot"]["friction_ratio_max_loaded"] is None
    assert s["timing"]["realtime_factor"] is None and s["extra"]["gain"] is None
    assert s["contacts"]["LeftFoot"]["cop_margin_min"] == -0.05


def test_summary_goes_to_the_fallback_when_its_path_fails(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    blocker = tmp_path / "file.txt"
    blocker.write_text("")
    config = Path("configs/half_sitting.yaml")
    written = write_summary(_summary(), blocker / "s.json", config)
    assert written == fallback_summary_path(config) and written.parent == tmp_path / "tmp"
    assert strict_load(written.read_text())["status"] == "fell"
    assert str(written) in capsys.readouterr().err
