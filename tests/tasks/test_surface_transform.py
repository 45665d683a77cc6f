"""``surface_transform``: target = env surface ∘ offset, FD-checked rows, config errors, MetaTasks use."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from robot_helpers import along, random_state

from fsm_balance.config.strict import build
from fsm_balance.config.yaml_io import parse_yaml
from fsm_balance.errors import ConfigError, Mark, UnknownNameError
from fsm_balance.robot.model import RobotModel
from fsm_balance.robot.module import rpy_to_matrix
from fsm_balance.solver.task import Task, build_task

H = 1e-6  # [s]
TABLE_R = rpy_to_matrix((0.1, -0.2, 0.3))
TABLE_P = np.array([0.4, -0.2, 0.8])  # [m]


def _ctl(**surfaces: tuple[np.ndarray, np.ndarray]) -> SimpleNamespace:
    """The part of a controller the task reads: ``sim.environment_surfaces``."""
    env = {"floor": (np.eye(3), np.zeros(3), (100.0, 100.0)), "TableTop": (TABLE_R, TABLE_P, (0.3, 0.4))}
    env.update({k: (R, p, (1.0, 1.0)) for k, (R, p) in surfaces.items()})
    return SimpleNamespace(sim=SimpleNamespace(environment_surfaces=env))


def _task(types: dict[str, type[Task]], model: RobotModel, yaml: str, ctl: object | None = None) -> Task:
    return build_task(types["surface_transform"], "st", parse_yaml(yaml, "<surface_transform>"), model, ctl or _ctl())


def test_target_is_the_env_surface_displaced_in_its_frame(task_types: dict[str, type[Task]], model: RobotModel) -> None:
    model.update(model.half_sitting_q(), np.zeros(model.nv))
    task = _task(task_types, model, "surface: RightHand\nenv_surface: TableTop\noffset_translation: [0.01, -0.02, 0.05]\noffset_rotation: [0, 0, 0.8]")
    np.testing.assert_allclose(task.target_position, TABLE_P + TABLE_R @ [0.01, -0.02, 0.05], atol=1e-12)
    np.testing.assert_allclose(task.target_rotation, TABLE_R @ rpy_to_matrix((0, 0, 0.8)), atol=1e-12)
    np.testing.assert_allclose(task.normal, TABLE_R[:, 2])
    R, p = model.frame_pose("RightHand")
    e = task.error()
    np.testing.assert_allclose(e[:3], task.target_position - p, atol=1e-12)
    np.testing.assert_allclose(e[3:], pin.log3(task.target_rotation @ R.T), atol=1e-12)
    # zero offset = the contact pose: same orientation as the env surface, origins coincide
    contact = _task(task_types, model, "surface: RightHand\nenv_surface: TableTop")
    np.testing.assert_allclose(contact.target_rotation, TABLE_R, atol=1e-12)
    np.testing.assert_allclose(contact.target_position, TABLE_P, atol=1e-12)


def test_set_offset_reset_and_current_offset(task_types: dict[str, type[Task]], model: RobotModel) -> None:
    model.update(model.half_sitting_q(), np.zeros(model.nv))
    task = _task(task_types, model, "surface: LeftHand\nenv_surface: TableTop")
    task.set_offset([0.0, 0.0, 0.1])
    np.testing.assert_allclose(task.target_position, TABLE_P + 0.1 * TABLE_R[:, 2], atol=1e-12)
    t, R = task.offset_of_current_pose()
    Rw, pw = model.frame_pose("LeftHand")
    np.testing.assert_allclose(TABLE_P + TABLE_R @ t, pw, atol=1e-12)
    np.testing.assert_allclose(TABLE_R @ R, Rw, atol=1e-12)
    task.set_target_velocity(np.ones(6))
    task.reset()  # mc_rtc: the target becomes the current pose
    np.testing.assert_allclose(task.error(), 0.0, atol=1e-12)
    np.testing.assert_allclose(task.target_velocity, 0.0)


@pytest.mark.parametrize("yaml", ["surface: RightHand\nenv_surface: TableTop\noffset_translation: [0, 0, 0.05]",
                                  "surface: LeftFoot\nenv_surface: floor\nexpressed_in: local"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_jacobian_and_bias_match_finite_differences(task_types: dict[str, type[Task]], model: RobotModel, yaml: str, seed: int) -> None:
    """As tests/tasks/test_task_jacobians.py, with the target moved onto the frame at (q, v)."""
    rng = np.random.default_rng(seed)
    q, v = random_state(model, rng)
    model.update(q, v)
    task = _task(task_types, model, yaml)
    task.reset()
    model.update(q, v)
    e0, J, bias = task.error().copy(), task.jacobian().copy(), task.jdot_v().copy()
    np.testing.assert_allclose(e0, 0.0, atol=1e-12)
    np.testing.assert_allclose(task.error_dot(), -J @ v, atol=1e-12)

    def at(t: float) -> tuple[np.ndarray, np.ndarray]:
        model.update(along(model, q, v, t), v)
        return task.error().copy(), task.jacobian().copy()

    (ep, Jp), (em, Jm) = at(H), at(-H)
    np.testing.assert_allclose(-(ep - em) / (2 * H), J @ v, atol=1e-6)
    if "local" in yaml:
        model.update(q, v)
        R0 = model.frame_pose(task.frame)[0]  # type: ignore[attr-defined]
        blocks = np.kron(np.eye(2), R0.T)
        world = _task(task_types, model, yaml.replace("local", "world"))
        np.testing.assert_allclose(J, blocks @ world.jacobian(), atol=1e-12)
        np.testing.assert_allclose(bias, blocks @ world.jdot_v(), atol=1e-12)
        model.update(along(model, q, v, H), v)
        Jp = world.jacobian().copy()
        model.update(along(model, q, v, -H), v)
        Jm = world.jacobian().copy()
        np.testing.assert_allclose(bias, blocks @ ((Jp - Jm) @ v) / (2 * H), atol=1e-5)
    else:
        np.testing.assert_allclose(bias, (Jp - Jm) @ v / (2 * H), atol=1e-5)


def test_config_errors(task_types: dict[str, type[Task]], model: RobotModel) -> None:
    with pytest.raises(ConfigError, match="give 'surface'"):
        _task(task_types, model, "body: R_WRIST_Y_S\nenv_surface: TableTop")
    with pytest.raises(UnknownNameError, match="Table"):
        _task(task_types, model, "surface: RightHand\nenv_surface: Table")
    with pytest.raises(ConfigError, match="environment surfaces"):
        build_task(task_types["surface_transform"], "st", parse_yaml("surface: RightHand\nenv_surface: floor", "<x>"), model, None)
    # at load time the scenario's env surface names are checked, with file:line
    ctx = model.module.names().with_names(env_surface=["floor", "TableTop"])
    raw = parse_yaml("surface: RightHand\nenv_surface: TableTp", "<scenario>")
    with pytest.raises(UnknownNameError, match="TableTp") as err:
        build(task_types["surface_transform"].Config, raw, mark=Mark("<scenario>", 1), path="t", ctx=ctx)
    assert err.value.mark is not None
