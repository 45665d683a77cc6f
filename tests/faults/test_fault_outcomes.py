"""Each fault kind on the real simulator: its declared outcome in the summary (fsm_balance/faults/monitor.py)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.control.loop import run_headless
from fsm_balance.control.summary import RunSummary
from fsm_balance.errors import ConfigError, RuntimeFault, UnknownNameError

HERE = Path(__file__).parent
STAND = HERE / "fault_stand.yaml"  # on_fault: SafeStand, sensor_hold 0.05 s, fail_hold_ticks 10 (50 ms)
UNTIL = 1.2  # [s] simulated


def run(faults: str, *more: str) -> tuple[RunSummary, RuntimeFault | None]:
    """The summary of a short run of fault_stand.yaml with ``faults`` (YAML), and its fault if any."""
    got: list[RunSummary] = []
    try:
        run_headless(load_scenario(STAND, [f"faults={faults}", *more]), until=UNTIL, on_end=got.append)
    except RuntimeFault as exc:
        return got[0], exc
    return got[0], None


def only_fault(summary: RunSummary) -> dict[str, object]:
    entries = summary.to_json()["faults"]
    assert len(entries) == 1, entries
    return entries[0]


@pytest.mark.parametrize("kind", ["ft_nan", "ft_dropout", "sensor_freeze"])
def test_short_sensor_fault_is_bridged(kind: str) -> None:
    summary, fault = run(f"[{{at: 0.5, duration: 0.02, kind: {kind}, target: LeftFoot}}]")
    assert fault is None and summary.status == "completed"
    assert only_fault(summary) == {"at": 0.5, "kind": kind, "target": "LeftFoot", "outcome": "bridged", "injected": True}
    assert summary.final_state == "Stand"


@pytest.mark.parametrize("kind", ["ft_nan", "ft_dropout", "sensor_freeze"])
def test_long_sensor_fault_falls_back(kind: str) -> None:
    summary, fault = run(f"[{{at: 0.5, duration: 0.3, kind: {kind}, target: RightFoot}}]")
    assert fault is None and not summary.fell
    assert only_fault(summary)["outcome"] == "fallback to SafeStand"
    assert summary.final_state == "SafeStand"


def test_long_sensor_fault_without_fallback_exits_4() -> None:
    summary, fault = run("[{at: 0.5, duration: 0.3, kind: ft_dropout, target: LeftFoot}]", "on_fault=null")
    assert fault is not None and "no on_fault state" in str(fault)
    assert summary.status.startswith("fault:") and only_fault(summary)["outcome"] == "unabsorbed"


def test_short_qp_fail_holds_the_command() -> None:
    summary, fault = run("[{at: 0.5, duration: 0.03, kind: qp_fail}]")
    assert fault is None and only_fault(summary)["outcome"] == "held"
    assert summary.qp_failures == 6 and summary.final_state == "Stand"


def test_qp_fail_longer_than_the_hold_falls_back() -> None:
    summary, fault = run("[{at: 0.5, duration: 0.1, kind: qp_fail}]")
    assert fault is None and only_fault(summary)["outcome"] == "fallback to SafeStand"
    assert summary.final_state == "SafeStand"


def test_qp_fail_the_fallback_cannot_absorb_exits_4() -> None:
    summary, fault = run("[{at: 0.5, duration: 0.3, kind: qp_fail}]")
    assert fault is not None and "fallback state 'SafeStand'" in str(fault)
    assert only_fault(summary)["outcome"] == "unabsorbed" and summary.status.startswith("fault:")


@pytest.mark.parametrize("kind", ["imu_noise", "encoder_noise"])
def test_noise_is_tolerated(kind: str) -> None:
    summary, fault = run(f"[{{at: 0.5, duration: 0.5, kind: {kind}, std: 0.002}}]")
    assert fault is None and not summary.fell
    assert only_fault(summary)["outcome"] == "tolerated"


def test_fault_after_the_end_is_not_reached() -> None:
    summary, _ = run("[{at: 5.0, kind: qp_fail}]")
    assert only_fault(summary)["outcome"] == "not reached"


def test_stuck_joint_holds_its_angle_against_the_command() -> None:
    ctl = Controller(load_scenario(STAND, ["faults=[{at: 0.1, duration: 10, kind: joint_stuck, target: R_KNEE}]"]))
    lay = ctl.sim.info.layout
    knee = ctl.sim.info.pin_qpos_adr[lay.joint_names.index("R_KNEE")]
    for _ in range(30):
        ctl.tick()
    stuck = float(ctl.sim.data.qpos[knee])
    q_ref = ctl.q.copy()
    q_ref[lay.idx_q[lay.joint_names.index("R_KNEE")]] += 0.3
    ctl.sim.set_joint_targets(q_ref, np.zeros(ctl.robot.nv))
    ctl.sim.step(50)
    assert abs(ctl.sim.data.qpos[knee] - stuck) < 0.3 / 10  # the 0.3 rad command moved it by less than a tenth
    summary = RunSummary.of(ctl, 0.0)
    assert only_fault(summary)["outcome"] == "tolerated"


def test_qp_failing_on_its_own_on_too_many_ticks_is_a_fault() -> None:
    def every_other_tick_fails(ctl: Controller) -> None:  # installed after the first tick: the QP fails on its own
        if not hasattr(ctl.solver, "real_solve"):
            ctl.solver.real_solve = ctl.solver.solve
            ctl.solver.solve = lambda: dataclasses.replace(ctl.solver.real_solve(), success=bool(ctl.ticks % 2))

    got: list[RunSummary] = []
    with pytest.raises(RuntimeFault, match="without an injected fault"):
        run_headless(load_scenario(STAND), until=0.5, on_tick=every_other_tick_fails, on_end=got.append)
    entry = only_fault(got[0])
    assert entry["kind"] == "qp_fail" and entry["injected"] is False and entry["outcome"] == "unabsorbed"


@pytest.mark.parametrize(("faults", "message"), [
    ("[{at: 1, kind: ft_nan, target: LeftFot}]", "did you mean 'LeftFoot'?"),
    ("[{at: 1, kind: ft_nan, target: Chest}]", "unknown surface with a force sensor 'Chest'"),
    ("[{at: 1, kind: joint_stuck, target: R_KNE}]", "did you mean 'R_KNEE'?"),
    ("[{at: 1, kind: joint_stuck}]", "needs a target"),
    ("[{at: 1, kind: qp_fail, target: LeftFoot}]", "takes no target"),
    ("[{at: 1, kind: qp_fial}]", "qp_fail"),
])
def test_bad_fault_is_a_config_error(faults: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace("?", r"\?").replace("'", "'")):
        load_scenario(STAND, [f"faults={faults}"])


def test_unknown_on_fault_state_names_the_states() -> None:
    with pytest.raises(UnknownNameError, match="did you mean 'SafeStand'"):
        load_scenario(STAND, ["on_fault=SafeStnd"])


def test_bad_target_line_in_a_file(tmp_path: Path) -> None:
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(STAND.read_text() + "faults:\n  - {at: 1.0, kind: ft_dropout, target: LeftFot}\n")
    lines = cfg.read_text().splitlines()
    with pytest.raises(ConfigError) as err:
        load_scenario(cfg)
    assert err.value.mark is not None and err.value.mark.line == len(lines)


def test_cli_unabsorbed_fault_exits_4_with_the_summary(tmp_path: Path) -> None:
    summary = tmp_path / "s.json"
    proc = subprocess.run([sys.executable, "-m", "fsm_balance.cli", "run", str(STAND), "--headless", "--duration", "1",
                           "--no-log", "--summary", str(summary), "--set", "faults=[{at: 0.2, duration: 0.5, kind: qp_fail}]"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 4, proc.stderr
    assert "Traceback" not in proc.stderr and "QP failed" in proc.stderr
    assert json.loads(summary.read_text())["faults"][0]["outcome"] == "unabsorbed"
