"""Finite-difference checks of every task type's Jacobian, Jdot·v and error rate.

Along q(t) = q ⊕ t v (constant v, so q̈ = 0) with the target held at the value x(q):
- the error's rate is −J v (e = target − x; for orientation rows log3(R* Rᵀ) has rate −ω at e = 0),
- d/dt (J v) = J̇ v for world-expressed rows; local rows are Rᵀ (frozen at the tick) times those.
"""

from __future__ import annotations

import numpy as np
import pytest
from robot_helpers import along, make_task, random_state

from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import Task

H = 1e-6  # [s]

CASES = [
    ("posture", ""),
    ("posture", "joints: [WAIST_P, R_KNEE, NECK_Y]\njointWeights: {R_KNEE: 3.0}"),
    ("com", ""),
    ("transform", "surface: LeftFoot"),
    ("transform", "body: R_WRIST_Y_S"),
    ("transform", "surface: RightHand\nexpressed_in: local"),
    ("position", "surface: LeftHand"),
    ("position", "body: PELVIS_S\nexpressed_in: local"),
    ("orientation", "body: WAIST_R_S"),
    ("orientation", "surface: RightFoot\nexpressed_in: local"),
]


def _task_at(
    types: dict[str, type[Task]], type_name: str, yaml: str, model: RobotModel, q: np.ndarray, v: np.ndarray
) -> Task:
    """A task built at (q, v), so its default target is x(q)."""
    model.update(q, v)
    return make_task(types, type_name, yaml, model)


def _eval_at(task: Task, model: RobotModel, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    model.update(q, v)
    return task.error().copy(), task.jacobian().copy(), task.jdot_v().copy()


@pytest.mark.parametrize(("type_name", "yaml"), CASES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_jacobian_and_bias_match_finite_differences(
    task_types: dict[str, type[Task]], model: RobotModel, type_name: str, yaml: str, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    q, v = random_state(model, rng)
    task = _task_at(task_types, type_name, yaml, model, q, v)
    e0, J, bias = _eval_at(task, model, q, v)
    np.testing.assert_allclose(e0, 0.0, atol=1e-12)
    np.testing.assert_allclose(task.error_dot(), -J @ v, atol=1e-12)
    ep, Jp, _ = _eval_at(task, model, along(model, q, v, H), v)
    em, Jm, _ = _eval_at(task, model, along(model, q, v, -H), v)
    np.testing.assert_allclose(-(ep - em) / (2 * H), J @ v, atol=1e-6)
    if "local" in yaml:
        # rows are R0ᵀ · world rows with R0 frozen at the tick: compare with the world-expressed twin
        world = _task_at(task_types, type_name, yaml.replace("local", "world"), model, q, v)
        model.update(q, v)
        R0 = model.frame_pose(task.frame)[0]  # type: ignore[attr-defined]
        blocks = np.kron(np.eye(task.dim // 3), R0.T)
        np.testing.assert_allclose(J, blocks @ world.jacobian(), atol=1e-12)
        np.testing.assert_allclose(bias, blocks @ world.jdot_v(), atol=1e-12)
        _, Jp, _ = _eval_at(world, model, along(model, q, v, H), v)
        _, Jm, _ = _eval_at(world, model, along(model, q, v, -H), v)
        np.testing.assert_allclose(bias, blocks @ ((Jp - Jm) @ v) / (2 * H), atol=1e-5)
    else:
        np.testing.assert_allclose(bias, (Jp - Jm) @ v / (2 * H), atol=1e-5)


@pytest.mark.parametrize(("type_name", "yaml"), CASES)
def test_objective_is_the_pd_acceleration(
    task_types: dict[str, type[Task]], model: RobotModel, type_name: str, yaml: str
) -> None:
    rng = np.random.default_rng(7)
    q, v = random_state(model, rng)
    task = _task_at(task_types, type_name, yaml, model, q, v)
    q2, v2 = random_state(model, rng, speed=0.2)
    q2[:7] = q[:7]
    model.update(q2, v2)  # away from the target
    task.set_stiffness(9.0)
    assert task.damping == pytest.approx(6.0)
    ff = rng.normal(size=task.dim)  # targets (and this feed-forward) are in world axes
    task.set_target_acceleration(ff)
    rot = np.eye(task.dim) if type_name == "posture" else np.kron(np.eye(task.dim // 3), task.rows_rotation().T)
    a_des = 9.0 * task.error() + 6.0 * task.error_dot() + rot @ ff
    np.testing.assert_allclose(task.desired_acceleration(), a_des, atol=1e-12)
    obj = task.objective()
    np.testing.assert_allclose(obj.reference, a_des - task.jdot_v(), atol=1e-12)
    np.testing.assert_allclose(obj.jacobian, task.jacobian())
    np.testing.assert_allclose(obj.weights, task.weight * task._dim_weight)
    assert task.eval() == pytest.approx(float(np.linalg.norm(task.error())))
    assert task.speed() == pytest.approx(float(np.linalg.norm(task.error_dot())))
