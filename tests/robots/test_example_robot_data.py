"""The generic ``example_robot_data:`` robot module: strict keys, and a robot folder with only a robot.yaml."""

from __future__ import annotations

from pathlib import Path

import pytest

from fsm_balance.errors import ConfigError, RobotModuleError
from fsm_balance.robot import example_robot_data
from fsm_balance.robot.module import load_robot_module

SURFACES = "surfaces: {LeftFoot: {body: pelvis, size: [0.2, 0.1]}}\n"
G1_URDF = "robots/g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf"
TALOS_SRDF = "robots/talos_data/srdf/talos.srdf"


def _folder(tmp_path: Path, text: str) -> Path:
    folder = tmp_path / "myrobot"
    folder.mkdir(parents=True)
    (folder / "robot.yaml").write_text("name: myrobot\n" + text)
    return folder


def _data(*files: str) -> Path | None:
    try:
        return example_robot_data.find_share_dir(files, "myrobot")
    except RobotModuleError:
        return None


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (SURFACES, "exactly one of 'urdf' or 'example_robot_data'"),
        (f"urdf: {{path: x.urdf}}\nexample_robot_data: {{urdf: {G1_URDF}}}\n" + SURFACES,
         "exactly one of 'urdf' or 'example_robot_data'"),
        (f"example_robot_data: {{urdf: {G1_URDF}, stance: standing}}\n" + SURFACES, "needs 'srdf'"),
        (f"example_robot_data: {{urdf: {G1_URDF}, srfd: x.srdf}}\n" + SURFACES, "srfd"),
    ],
)
def test_keys_are_strict(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_robot_module(str(_folder(tmp_path, text)))


@pytest.mark.skipif(_data(G1_URDF) is None, reason="example-robot-data is not installed: pip install 'fsm-balance[talos]'")
def test_a_folder_with_only_robot_yaml_loads_by_path(tmp_path: Path) -> None:
    folder = _folder(tmp_path, f"example_robot_data: {{urdf: {G1_URDF}}}\n"
                               "surfaces: {LeftFoot: {body: left_ankle_roll_link, size: [0.2, 0.07]}}\n")
    module = load_robot_module(str(folder))
    assert module.hooks is None and module.root_link == "pelvis"
    assert module.urdf_path == _data(G1_URDF) / G1_URDF  # type: ignore[operator]
    assert set(module.half_sitting.values()) == {0.0}  # no SRDF, no half_sitting: every joint at 0


@pytest.mark.skipif(_data(TALOS_SRDF) is None, reason="example-robot-data is not installed: pip install 'fsm-balance[talos]'")
def test_srdf_stance_and_yaml_overrides(tmp_path: Path) -> None:
    folder = _folder(tmp_path, "example_robot_data:\n  urdf: robots/talos_data/robots/talos_reduced.urdf\n"
                               f"  srdf: {TALOS_SRDF}\n  stance: half_sitting\n"
                               "half_sitting: {leg_left_4_joint: 0.5}\n"
                               "surfaces: {LeftFoot: {body: leg_left_6_link, size: [0.2, 0.1]}}\n")
    hs = load_robot_module(str(folder)).half_sitting
    assert hs["leg_left_4_joint"] == 0.5  # the YAML wins
    assert hs["leg_right_4_joint"] == pytest.approx(0.859395)  # talos.srdf half_sitting
    bad = _folder(tmp_path / "b", "example_robot_data:\n  urdf: robots/talos_data/robots/talos_reduced.urdf\n"
                                  f"  srdf: {TALOS_SRDF}\n  stance: no_such_state\n"
                                  "surfaces: {LeftFoot: {body: leg_left_6_link, size: [0.2, 0.1]}}\n")
    with pytest.raises(RobotModuleError, match="no group_state 'no_such_state'"):
        _ = load_robot_module(str(bad)).half_sitting
