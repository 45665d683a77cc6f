"""configs/compliant_standing.yaml end to end: the compliant balance controller on pads survives
the three scripted torso pushes that make HalfSitting alone fail (real MuJoCo, both modes)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from fsm_balance.control.runner import RunOptions, run_scenario

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "configs/compliant_standing.yaml"


def run(tmp_path: Path, *overrides: str, duration: float = 12.0) -> dict[str, Any]:
    import json

    summary = tmp_path / "summary.json"
    rc = run_scenario(RunOptions(config=CONFIG, overrides=list(overrides), headless=True, duration=duration,
                                 summary=summary, write_log=False))
    data = json.loads(summary.read_text())
    data["exit_code"] = rc
    return data


@pytest.mark.slow
def test_compliant_balance_survives_the_pushes(tmp_path: Path) -> None:
    s = run(tmp_path)
    assert s["exit_code"] == 0 and s["fell"] is False
    assert s["states_visited"] == ["Stand", "Balance"]
    assert s["qp_failures"] == 0
    assert s["pushes"] == 3
    assert s["extra"]["balance"]["captures"] == 1 and s["extra"]["balance"]["nx"] == 36
    recovery = s["push_recovery"]
    assert [r["force"] for r in recovery] == [[180.0, 0.0, 0.0], [-125.0, 0.0, 0.0], [0.0, 160.0, 0.0]]
    for r in recovery:  # every push is recovered before the next one (3 s later)
        assert r["com_error_peak"] < 0.1, r
        assert r["com_error_end"] < 0.005, r  # residual: the soles slip ~2 mm on the pads while tipping
    assert s["com_error_final"] < 0.005


@pytest.mark.slow
def test_halfsitting_alone_fails_under_the_same_pushes(tmp_path: Path) -> None:
    s = run(tmp_path, "states.Balance.base=Stand")
    lifted = any(c["lifted_ticks"] > 0 for c in s["contacts"].values())
    cop_out = s["cop_margin_min"] is not None and s["cop_margin_min"] <= 0.0
    assert s["fell"] or lifted or cop_out
    assert s["fell"]  # measured: the +180 N push topples it


@pytest.mark.slow
def test_torque_mode_stands_and_survives(tmp_path: Path) -> None:
    s = run(tmp_path, "simulation.control_mode=torque")
    assert s["fell"] is False and s["pushes"] == 3 and s["qp_failures"] == 0
    assert s["control_mode"] == "torque"


@pytest.mark.slow
def test_talos_runs_compliant_standing_with_no_code_change(tmp_path: Path) -> None:
    from fsm_balance.errors import RobotModuleError
    from fsm_balance.robot.module import load_robot_module

    try:
        load_robot_module("talos").urdf_text  # noqa: B018  (finds the example-robot-data files)
    except RobotModuleError as exc:
        pytest.skip(f"Talos needs the optional extra: {exc}")
    s = run(tmp_path, "robot=talos")
    assert s["robot"] == "talos" and s["fell"] is False and s["pushes"] == 3
    assert all(p["body"] == "torso_2_link" for p in s["push_log"])
    assert s["qp_failures"] == 0


@pytest.mark.slow
def test_contact_limits_in_the_law_hold_through_the_pushes(tmp_path: Path) -> None:
    """With the law's contact limits on (eq. C.1–C.2; the scenario's documented --set): the projection
    acts during the pushes, never fails nor needs its soft fallback, and the robot stands with both
    soles loaded."""
    s = run(tmp_path, "states.Compliant.limits={friction: 0.7, cop: true, min_force: 10.0, horizon: [0.1]}")
    assert s["exit_code"] == 0 and s["fell"] is False and s["pushes"] == 3
    limits = s["extra"]["balance"]["limits"]
    assert limits["optimal"] > 0  # the LQR command left the admissible set and was projected
    assert limits["failed"] == 0 and limits["softened"] == 0
    assert limits["ticks"] == limits["inactive"] + limits["optimal"]
    assert all(c["lifted_ticks"] == 0 for c in s["contacts"].values())
