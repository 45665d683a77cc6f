"""The Unitree G1 robot module (``example-robot-data``, no robot.py): loading, surfaces, standing, scenarios."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from robot_helpers import run_summary

from fsm_balance.errors import RobotModuleError
from fsm_balance.robot import example_robot_data
from fsm_balance.robot.module import RobotModule, load_robot_module

ROOT = Path(__file__).resolve().parents[2]
G1_URDF = "robots/g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf"


def _g1_data() -> Path | None:
    try:
        return example_robot_data.find_share_dir([G1_URDF], "g1")
    except RobotModuleError:
        return None


requires_g1 = pytest.mark.skipif(
    _g1_data() is None, reason="example-robot-data (G1 URDF) is not installed: pip install 'fsm-balance[talos]'"
)


@pytest.fixture(scope="module")
def g1() -> RobotModule:
    return load_robot_module("g1")


def test_missing_data_names_the_extra(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(example_robot_data, "candidates", lambda: [tmp_path / "share" / "example-robot-data"])
    with pytest.raises(RobotModuleError, match=re.escape("pip install 'fsm-balance[talos]'")) as err:
        load_robot_module("g1")
    assert G1_URDF in str(err.value)


@requires_g1
def test_module_loads(g1: RobotModule) -> None:
    assert g1.hooks is None  # YAML only: the example_robot_data section supplies the URDF
    assert g1.root_link == "pelvis"
    assert len(g1.actuated_joints) == 43
    assert len(g1.qp_joints) == 29 and not any("_hand_" in j for j in g1.qp_joints)
    assert "package://" not in g1.urdf_text
    meshes = re.findall(r'<mesh filename="([^"]+)"', g1.urdf_text)
    assert meshes and all(Path(m).is_file() for m in meshes)
    assert g1.half_sitting["left_knee_joint"] == pytest.approx(0.669)
    assert g1.half_sitting["waist_pitch_joint"] == 0.0


@requires_g1
def test_standing_pose_and_surfaces(g1: RobotModule) -> None:
    import pinocchio as pin

    from fsm_balance.robot.model import RobotModel

    model = RobotModel(g1)
    full = pin.buildModelFromXML(g1.urdf_text, pin.JointModelFreeFlyer())
    assert model.mass == pytest.approx(pin.computeTotalMass(full), rel=1e-12)
    q = model.standing_q()
    model.update(q, np.zeros(model.nv))
    soles = []
    for side in ("left", "right"):
        R, p = model.frame_pose(f"{side.capitalize()}Foot")
        assert R[:, 2] == pytest.approx([0.0, 0.0, 1.0], abs=1e-9) and p[2] == pytest.approx(0.0, abs=1e-9)
        soles.append(p)
        R, p = model.frame_pose(f"{side.capitalize()}Hand")
        _, p_palm = model.frame_pose(f"{side}_hand_palm_link")
        assert R[:, 2] @ (p_palm - p) > 0.0  # z into the hand: the palm link's origin is inside
        assert R[:, 0] @ (model.frame_pose(f"{side}_hand_index_0_link")[1] - p) > 0.0  # x towards the fingers
    data = model.model.createData()
    com = pin.centerOfMass(model.model, data, q)
    assert com[:2] == pytest.approx(np.mean(soles, axis=0)[:2], abs=1e-6)
    assert com[2] > 0.6  # [m] knees bent but standing tall (0.666 m)


@requires_g1
def test_scene_sensors_on_the_geom_bodies(g1: RobotModule) -> None:
    from fsm_balance.config.strict import defaults
    from fsm_balance.robot.model import RobotModel
    from fsm_balance.sim.config import EnvironmentConfig, SimulationConfig
    from fsm_balance.sim.scene import build_scene

    model = RobotModel(g1)
    mj, info = build_scene(g1, defaults(SimulationConfig), defaults(EnvironmentConfig), model.standing_q())
    assert float(mj.body_mass.sum()) == pytest.approx(model.mass, rel=1e-9)
    assert {s.surface for s in info.force_sensors.values()} == {"LeftFoot", "RightFoot", "LeftHand", "RightHand"}
    for name, sensor in info.force_sensors.items():
        geom_body = mj.body(int(mj.geom_bodyid[info.surface_geoms[sensor.surface]])).name
        assert mj.body(sensor.body_id).name == geom_body == g1.config.surfaces[sensor.surface].body, name


@requires_g1
@pytest.mark.parametrize("config", ["configs/compliant_standing.yaml", "configs/hand_on_table.yaml"])
def test_scenarios_resolve_for_g1(config: str) -> None:
    """The robots.g1 sections name only G1 bodies: every state, task and push resolves at load time."""
    from fsm_balance.config.loader import load_scenario

    scenario = load_scenario(ROOT / config, ["robot=g1"])
    assert {p.body for p in scenario.config.perturbations} == {"torso_link"}


def _run(tmp_path: Path, config: str, duration: float, *overrides: str) -> dict:
    return run_summary(tmp_path, ROOT / config, duration, "robot=g1", *overrides)


@requires_g1
@pytest.mark.slow
@pytest.mark.parametrize("backend", ["native", "placo"])
def test_g1_stands(tmp_path: Path, backend: str) -> None:
    s = _run(tmp_path, "configs/half_sitting.yaml", 5.0, f"solver.backend={backend}")
    assert s["fell"] is False and s["status"] == "completed" and s["robot"] == "g1"
    assert s["backend"] == backend and s["qp_failures"] == 0
    assert s["com_error_max"] < 0.002  # [m] servo sag: 0.13 mm measured
    from fsm_balance.mechanics import GRAVITY_ACCELERATION
    from fsm_balance.robot.model import RobotModel

    weight = RobotModel(load_robot_module("g1")).mass * GRAVITY_ACCELERATION  # [N]
    for foot in ("LeftFoot", "RightFoot"):
        c = s["contacts"][foot]
        assert c["lifted_ticks"] == 0 and c["cop_margin_min"] > 0.02
        assert 0.4 * weight < c["normal_force_mean"] < 0.6 * weight


@requires_g1
@pytest.mark.slow
@pytest.mark.parametrize("backend", ["native", "placo"])
def test_g1_compliant_standing_first_push(tmp_path: Path, backend: str) -> None:
    """The robots.g1 section: the balance captures and survives the first (+x) push at 3 s."""
    s = _run(tmp_path, "configs/compliant_standing.yaml", 5.0, f"solver.backend={backend}")
    assert s["fell"] is False and s["qp_failures"] == 0
    assert s["states_visited"] == ["Stand", "Balance"] and s["pushes"] == 1
    assert s["push_log"][0]["body"] == "torso_link"


@requires_g1
@pytest.mark.slow
def test_g1_hand_on_table_reaches(tmp_path: Path) -> None:
    """The robots.g1 section of hand_on_table: names resolve and the CoM shift and lift start upright."""
    s = _run(tmp_path, "configs/hand_on_table.yaml", 6.0)
    assert s["fell"] is False and s["qp_failures"] == 0
    assert s["states_visited"][:2] == ["Stand", "Shift"]
