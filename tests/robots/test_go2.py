"""The Unitree Go2 robot module (``example-robot-data``, no robot.py): point feet, standing, the quadruped scenario."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from robot_helpers import run_summary

from fsm_balance.errors import RobotModuleError
from fsm_balance.robot import example_robot_data
from fsm_balance.robot.module import RobotModule, load_robot_module

ROOT = Path(__file__).resolve().parents[2]
GO2_URDF = "robots/go2_description/urdf/go2.urdf"
FEET = ("FrontLeftFoot", "FrontRightFoot", "RearLeftFoot", "RearRightFoot")


def _go2_data() -> Path | None:
    try:
        return example_robot_data.find_share_dir([GO2_URDF], "go2")
    except RobotModuleError:
        return None


requires_go2 = pytest.mark.skipif(
    _go2_data() is None, reason="example-robot-data (Go2 URDF) is not installed: pip install 'fsm-balance[talos]'"
)

STAND = """
robot: go2
timestep: 0.005
simulation: {timestep: 0.001, control_mode: position}
contacts:
  - {robot_surface: FrontLeftFoot, env_surface: floor}
  - {robot_surface: FrontRightFoot, env_surface: floor}
  - {robot_surface: RearLeftFoot, env_surface: floor}
  - {robot_surface: RearRightFoot, env_surface: floor}
states:
  Stand: {base: HalfSitting}
init: Stand
transitions: []
"""


@pytest.fixture(scope="module")
def go2() -> RobotModule:
    return load_robot_module("go2")


@requires_go2
def test_module_loads_with_point_feet(go2: RobotModule) -> None:
    assert go2.hooks is None and go2.root_link == "base"
    assert len(go2.qp_joints) == 12
    assert go2.half_sitting["FL_thigh_joint"] == pytest.approx(0.785)  # the SRDF's standing stance
    assert all(go2.surfaces[f].point and go2.surfaces[f].half_extents == (0.0, 0.0) for f in FEET)


@requires_go2
def test_standing_pose_feet_level_under_the_hips(go2: RobotModule) -> None:
    from fsm_balance.robot.model import RobotModel

    model = RobotModel(go2)
    q = model.half_sitting_q()
    model.update(q, np.zeros(model.nv))
    assert model.frame_pose("base")[0] == pytest.approx(np.eye(3), abs=1e-9)  # the trunk level
    for foot, hip in zip(FEET, ("FL_thigh", "FR_thigh", "RL_thigh", "RR_thigh")):
        R, p = model.frame_pose(foot)
        assert R == pytest.approx(np.eye(3), abs=1e-4)  # the surface frame is level at the stance
        assert p[2] == pytest.approx(0.0, abs=1e-4)
        assert abs(p[0] - model.frame_pose(hip)[1][0]) < 0.044  # [m] under the hip: within a foot diameter


@requires_go2
def test_scene_point_geoms_and_sensors(go2: RobotModule) -> None:
    import mujoco

    from fsm_balance.config.strict import defaults
    from fsm_balance.robot.model import RobotModel
    from fsm_balance.sim.config import EnvironmentConfig, SimulationConfig
    from fsm_balance.sim.scene import build_scene

    mj, info = build_scene(go2, defaults(SimulationConfig), defaults(EnvironmentConfig), RobotModel(go2).standing_q())
    for foot in FEET:
        assert mj.geom_type[info.surface_geoms[foot]] == mujoco.mjtGeom.mjGEOM_SPHERE
    assert {s.surface for s in info.force_sensors.values()} == set(FEET)


def test_point_wrench_cone_has_no_moment() -> None:
    from fsm_balance.mechanics import wrench_cone

    G, h = wrench_cone(friction=0.7, half_extents=(0.0, 0.0), yaw=True)
    for moment in np.eye(3):
        w = np.concatenate([[0.0, 0.0, 10.0], 1e-3 * moment])
        assert np.any(G @ w > h + 1e-12)  # any moment at a point is outside the cone
    assert np.all(G @ np.array([1.0, -1.0, 10.0, 0.0, 0.0, 0.0]) <= h)


def _run(tmp_path: Path, config: Path, duration: float, *overrides: str) -> dict:
    return run_summary(tmp_path, config, duration, *overrides)


@requires_go2
@pytest.mark.slow
@pytest.mark.parametrize("backend", ["native", "placo"])
def test_go2_stands(tmp_path: Path, backend: str) -> None:
    config = tmp_path / "stand.yaml"
    config.write_text(STAND)
    s = _run(tmp_path, config, 5.0, f"solver.backend={backend}")
    assert s["fell"] is False and s["status"] == "completed" and s["robot"] == "go2"
    assert s["backend"] == backend and s["qp_failures"] == 0
    for foot in FEET:
        assert s["contacts"][foot]["lifted_ticks"] == 0 and s["contacts"][foot]["edge_ticks"] == 0


@requires_go2
@pytest.mark.slow
def test_quadruped_standing_first_push(tmp_path: Path) -> None:
    """The compliant balance captures on four point feet and survives the +x push at 3 s."""
    s = _run(tmp_path, ROOT / "configs/quadruped_standing.yaml", 4.5)
    assert s["fell"] is False and s["qp_failures"] == 0
    assert "Balance" in s["states_visited"] and s["pushes"] == 1
    assert s["extra"]["balance"]["contacts"] == list(FEET)


@requires_go2
@pytest.mark.slow
def test_quadruped_contact_sequence(tmp_path: Path) -> None:
    """Lift the front-left foot, balance on three, put it back: the balance re-captures 4 → 3 → 4 feet."""
    s = _run(tmp_path, ROOT / "configs/quadruped_standing.yaml", 16.0)
    assert s["fell"] is False and s["qp_failures"] == 0
    assert s["states_visited"][-3:] == ["Lift", "Dwell", "Land"]
    assert s["extra"]["balance"]["captures"] == 3
    assert sorted(s["extra"]["balance"]["contacts"]) == sorted(FEET)


@requires_go2
@pytest.mark.slow
def test_quadruped_contact_sequence_torque_mode(tmp_path: Path) -> None:
    """Torque mode (the config's control_modes section): the three pushes, then the CoM shift over
    three feet, the lift and the landing, without a fall or a QP failure (without the section the
    stance chatters at 100 Hz and falls after the +y push)."""
    s = _run(tmp_path, ROOT / "configs/quadruped_standing.yaml", 16.0, "simulation.control_mode=torque")
    assert s["fell"] is False and s["qp_failures"] == 0 and s["pushes"] == 3
    assert s["states_visited"][-5:] == ["Settle", "Shift", "Lift", "Dwell", "Land"]
    assert sorted(s["extra"]["balance"]["contacts"]) == sorted(FEET)
