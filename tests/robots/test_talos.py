"""The Talos robot module (optional ``example-robot-data`` extra): loading, model, surfaces, standing."""

from __future__ import annotations

import importlib.metadata
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from robot_helpers import run_summary

from fsm_balance.errors import RobotModuleError
from fsm_balance.robot import example_robot_data
from fsm_balance.robot.module import RobotModule, load_robot_module

ROOT = Path(__file__).resolve().parents[2]


TALOS_FILES = ("robots/talos_data/robots/talos_reduced.urdf", "robots/talos_data/srdf/talos.srdf")


def _talos_data() -> Path | None:
    try:
        return example_robot_data.find_share_dir(TALOS_FILES, "talos")
    except RobotModuleError:
        return None


def _distribution_installed() -> bool:
    try:
        importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


DATA = _talos_data()
requires_talos = pytest.mark.skipif(
    DATA is None, reason="example-robot-data (Talos URDF/SRDF) is not installed: pip install 'fsm-balance[talos]'"
)


@pytest.fixture(scope="module")
def talos() -> RobotModule:
    return load_robot_module("talos")


def test_installed_data_is_found() -> None:
    if not _distribution_installed():
        pytest.skip("example-robot-data is not installed: pip install 'fsm-balance[talos]'")
    assert DATA is not None and (DATA / "robots/talos_data/srdf/talos.srdf").is_file()


def test_missing_data_names_the_extra(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    def not_installed(name: str) -> importlib.metadata.Distribution:
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", not_installed)
    monkeypatch.setattr(sys, "path", [str(tmp_path)])
    monkeypatch.setattr(sys, "prefix", str(tmp_path))
    monkeypatch.setattr(example_robot_data, "candidates", lambda: [tmp_path / "share" / "example-robot-data"])
    with pytest.raises(RobotModuleError, match=re.escape("pip install 'fsm-balance[talos]'")):
        example_robot_data.find_share_dir(TALOS_FILES, "talos")
    if not Path("/opt/openrobots/share/example-robot-data").is_dir():
        with pytest.raises(RobotModuleError, match=re.escape("pip install 'fsm-balance[talos]'")):
            load_robot_module("talos")


@requires_talos
def test_module_loads(talos: RobotModule) -> None:
    assert talos.root_link == "base_link"
    assert len(talos.actuated_joints) == 32
    assert talos.qp_joints == [j for j in talos.actuated_joints if not j.startswith("gripper_")]
    assert "package://" not in talos.urdf_text
    meshes = re.findall(r'<mesh filename="([^"]+)"', talos.urdf_text)
    assert meshes and all(Path(m).is_file() for m in meshes)
    hs = talos.half_sitting  # talos.srdf group_state half_sitting
    assert hs["leg_left_4_joint"] == pytest.approx(0.859395)
    assert hs["arm_right_1_joint"] == pytest.approx(-0.25847)
    assert hs["gripper_left_joint"] == 0.0


@requires_talos
def test_mass_and_sizes_match_pinocchio(talos: RobotModule) -> None:
    import pinocchio as pin

    from fsm_balance.robot.model import RobotModel

    model = RobotModel(talos)
    full = pin.buildModelFromXML(talos.urdf_text, pin.JointModelFreeFlyer())
    assert model.mass == pytest.approx(pin.computeTotalMass(full), rel=1e-12)
    assert model.mass == pytest.approx(90.272, abs=1e-3)  # [kg]
    assert (model.nq, model.nv) == (37, 36)


@requires_talos
def test_surfaces_on_the_bodies_owning_the_geoms(talos: RobotModule) -> None:
    from fsm_balance.config.strict import defaults
    from fsm_balance.robot.model import RobotModel
    from fsm_balance.sim.config import EnvironmentConfig, SimulationConfig
    from fsm_balance.sim.scene import build_scene

    bodies = {"LeftFoot": "leg_left_6_link", "RightFoot": "leg_right_6_link",
              "LeftHand": "gripper_left_base_link", "RightHand": "gripper_right_base_link"}
    assert {s: surf.body for s, surf in talos.surfaces.items()} == bodies
    assert {f.surface for f in talos.config.force_sensors.values()} == set(bodies)
    model = RobotModel(talos)
    q = model.half_sitting_q()
    model.update(q, np.zeros(model.nv))
    for side in ("left", "right"):
        R, p = model.frame_pose(f"{side.capitalize()}Foot")
        _, p_sole = model.frame_pose(f"{side}_sole_link")
        assert R[:, 2] == pytest.approx([0.0, 0.0, 1.0], abs=1e-9)  # levelled, z into the foot
        assert p[2] == pytest.approx(0.0, abs=1e-9) and p_sole[2] == pytest.approx(0.0, abs=1e-9)
        R, p = model.frame_pose(f"{side.capitalize()}Hand")
        for link in ("gripper_{}_base_link", "gripper_{}_fingertip_1_link"):
            _, p_link = model.frame_pose(link.format(side))
            inside = R[:, 2] @ (p_link - p)
            assert inside > 0.0 if "base" in link else inside < 0.0  # palm z into the gripper, fingers outside
    mj, info = build_scene(talos, defaults(SimulationConfig), defaults(EnvironmentConfig), model.standing_q())
    assert float(mj.body_mass.sum()) == pytest.approx(model.mass, rel=1e-9)
    for name, sensor in info.force_sensors.items():
        body = mj.body(sensor.body_id).name
        assert body == bodies[sensor.surface] == mj.body(int(mj.geom_bodyid[info.surface_geoms[sensor.surface]])).name, name


@requires_talos
@pytest.mark.slow
@pytest.mark.parametrize("backend", ["native", "placo"])
def test_talos_stands_in_half_sitting(tmp_path: Path, backend: str) -> None:
    s = run_summary(tmp_path, ROOT / "configs/half_sitting.yaml", 10.0, "robot=talos", f"solver.backend={backend}", timeout=300.0)
    assert s["fell"] is False and s["status"] == "completed" and s["robot"] == "talos"
    assert s["backend"] == backend and s["qp_failures"] == 0
    assert s["com_drift_max"] < 0.002  # [m] measured 0.36 mm
    assert s["com_error_max"] < 0.005  # [m] servo sag, measured 3.5 mm
    for foot in ("LeftFoot", "RightFoot"):
        c = s["contacts"][foot]
        assert c["cop_margin_min"] > 0.03 and c["lifted_ticks"] == 0
        assert 400.0 < c["normal_force_mean"] < 485.0  # about half of 885.6 N each
