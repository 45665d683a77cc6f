"""Task YAML keys, targets, setters and errors; the by-path plugin loader."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from robot_helpers import make_task

from fsm_balance.config.yaml_io import parse_yaml
from fsm_balance.errors import (
    ConfigError,
    PluginError,
    UnknownKeyError,
    UnknownNameError,
)
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.plugins import builtin_tasks_dir, load_task_types
from fsm_balance.solver.task import Task, build_task


def test_builtin_types_load_by_path_under_unique_names(task_types: dict[str, type[Task]]) -> None:
    assert set(task_types) >= {"posture", "com", "transform", "position", "orientation"}
    for cls in task_types.values():
        assert cls.__module__.startswith("fsm_balance.plugins.tasks_")
        assert sys.modules[cls.__module__].__file__ is not None
        assert Path(sys.modules[cls.__module__].__file__).parent == builtin_tasks_dir()  # type: ignore[arg-type]
    assert load_task_types() == task_types  # loading again reuses the modules


def test_plugin_errors(tmp_path: Path) -> None:
    (tmp_path / "no_export.py").write_text("X = 1\n")
    with pytest.raises(PluginError, match="must export TASKS"):
        load_task_types([tmp_path])
    (tmp_path / "no_export.py").unlink()
    (tmp_path / "broken.py").write_text("import not_a_module_anywhere\n")
    with pytest.raises(PluginError, match="import failed"):
        load_task_types([tmp_path])
    (tmp_path / "broken.py").write_text("TASKS = {'x': int}\n")
    with pytest.raises(PluginError, match="not a subclass"):
        load_task_types([tmp_path])
    (tmp_path / "broken.py").write_text("from fsm_balance.solver.task import Task\nTASKS = {'posture': Task}\n")
    with pytest.raises(PluginError, match="already defined"):
        load_task_types([builtin_tasks_dir(), tmp_path])
    with pytest.raises(PluginError, match="does not exist"):
        load_task_types([tmp_path / "missing"])


def test_posture_keys(task_types: dict[str, type[Task]], model: RobotModel) -> None:
    t = make_task(task_types, "posture", "stiffness: 4\ntarget: {WAIST_P: 0.2}\njointWeights: {WAIST_P: 3}", model)
    assert t.damping == pytest.approx(4.0)
    assert t.target_dict()["WAIST_P"] == 0.2
    assert t.target_dict()["L_KNEE"] == model.q[model.q_index("L_KNEE")]
    assert t.row_weights()[t.joints.index("WAIST_P")] == 3.0
    t.set_target(model.module.half_sitting)  # a whole stance: locked finger joints are ignored
    assert t.target_dict()["WAIST_P"] == model.module.half_sitting["WAIST_P"]
    with pytest.raises(UnknownNameError):
        t.set_target({"KNE": 0.1})
    t.reset()
    assert t.eval() == 0.0
    sel = make_task(task_types, "posture", "joints: [NECK_Y, NECK_P]\ndimWeight: [1, 2]", model)
    assert sel.dim == 2 and sel.jacobian()[1, model.v_index("NECK_P")] == 1.0
    with pytest.raises(UnknownNameError) as err:
        make_task(task_types, "posture", "joints: [NECK_X]", model)
    assert err.value.path == "joints" and "NECK_Y" in str(err.value)


def test_com_keys(task_types: dict[str, type[Task]], model: RobotModel) -> None:
    com0 = model.com()
    t = make_task(task_types, "com", "target: [0.1, 0.0, 0.7]", model)
    np.testing.assert_allclose(t.target, [0.1, 0.0, 0.7])
    t = make_task(task_types, "com", "com: [0.1, 0.0, 0.7]\nmove_com: [0, 0, 0.05]", model)
    np.testing.assert_allclose(t.target, [0.1, 0.0, 0.75])
    t = make_task(task_types, "com", "above: [LeftFoot, RightFoot]\ndimWeight: [1, 1, 0]", model)
    np.testing.assert_allclose(t.target, [0.0, 0.0, com0[2]], atol=1e-12)
    np.testing.assert_allclose(t.row_weights(), [1, 1, 0])
    t.move_target([0.0, 0.0, -0.1])
    assert t.error()[2] == pytest.approx(-0.1)
    observed = RobotModel(model.module)  # its feet 3 cm forward of the control robot's
    q = model.q.copy()
    q[0] += 0.03
    observed.update(q, model.v)
    for running, x in ((True, 0.03), (False, 0.0)):  # balance running: the observed feet, else the control ones
        ctl = SimpleNamespace(real=observed, robot=model, balance=SimpleNamespace(running=running))
        t = build_task(task_types["com"], "com", parse_yaml("above: [LeftFoot, RightFoot]", "<com>"), model, ctl)
        np.testing.assert_allclose(t.target[:2], [x, 0.0], atol=1e-12)
    with pytest.raises(ConfigError, match="once"):
        make_task(task_types, "com", "target: [0, 0, 1]\ncom: [0, 0, 1]", model)
    with pytest.raises(UnknownKeyError, match="did you mean 'move_com'"):
        make_task(task_types, "com", "move_cm: [0, 0, 1]", model)


def test_frame_task_keys(task_types: dict[str, type[Task]], model: RobotModel) -> None:
    t = make_task(
        task_types,
        "transform",
        "surface: LeftHand\ntarget: {translation: [0.3, 0.2, 1.0], rotation: [0.0, 0.5, 0.0]}",
        model,
    )
    np.testing.assert_allclose(t.target_position, [0.3, 0.2, 1.0])
    np.testing.assert_allclose(t.target_rotation, pin.rpy.rpyToMatrix(0.0, 0.5, 0.0), atol=1e-12)
    p = model.frame_pose("LeftHand")[1]
    t = make_task(
        task_types, "transform", "surface: LeftHand\nmove: {translation: [0, 0, 0.05], rotation: [0, 0, 0.1]}", model
    )
    np.testing.assert_allclose(t.target_position, p + [0, 0, 0.05])
    np.testing.assert_allclose(t.error()[3:], [0, 0, 0.1], atol=1e-12)  # world-frame rotation vector
    t = make_task(task_types, "position", "body: R_WRIST_Y_S\nposition: [0.3, -0.2, 1.0]", model)
    assert t.dim == 3 and t.placo_frame() == "R_WRIST_Y_S"
    t = make_task(task_types, "orientation", "surface: RightFoot\norientation: [0.1, 0, 0]", model)
    np.testing.assert_allclose(
        pin.exp3(t.error()) @ model.frame_pose("RightFoot")[0], pin.rpy.rpyToMatrix(0.1, 0, 0), atol=1e-12
    )
    with pytest.raises(ConfigError, match="exactly one"):
        make_task(task_types, "position", "surface: LeftHand\nbody: PELVIS_S", model)
    with pytest.raises(UnknownNameError, match="did you mean 'LeftHand'"):
        make_task(task_types, "transform", "surface: LeftHnd", model)
    with pytest.raises(UnknownNameError):
        make_task(task_types, "orientation", "body: PELVIS", model)
    with pytest.raises(ConfigError, match="6 dimensions"):
        make_task(task_types, "transform", "surface: LeftHand\ndimWeight: [1, 1]", model)
    with pytest.raises(ConfigError, match="valid options: local, world"):
        make_task(task_types, "transform", "surface: LeftHand\nexpressed_in: base", model)


def test_live_setters(task_types: dict[str, type[Task]], model: RobotModel) -> None:
    t = make_task(task_types, "com", "weight: 10\nstiffness: 25\ndamping: 3", model)
    assert (t.weight, t.stiffness, t.damping) == (10.0, 25.0, 3.0)
    t.set_weight(5.0)
    t.set_stiffness(16.0)
    assert t.damping == 8.0
    t.set_stiffness(16.0, damping=1.0)
    assert t.damping == 1.0
    t.set_dim_weight([1.0, 0.0, 1.0])
    np.testing.assert_allclose(t.row_weights(), [5.0, 0.0, 5.0])
    for bad in (lambda: t.set_weight(-1.0), lambda: t.set_stiffness(-1.0), lambda: t.set_damping(float("nan"))):
        with pytest.raises(ConfigError):
            bad()
