"""Closed loops on the QP: a task alone, integrated with q̈, drives the robot to its target; limits hold."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from solver_helpers import integrate, make_task

from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.config import SolverConfig
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.qp import QPSolver
from fsm_balance.solver.task import Task


def _fixed_feet(
    model: RobotModel, types: dict[str, type[Task]], backend: str = "native", damping: float = 20.0
) -> QPSolver:
    """Feet held by contacts with critically damped Baumgarte terms (ω = 10 rad/s) against drift."""
    solver = QPSolver(model, SolverConfig(backend=backend), dt=0.005)
    solver.add_task(make_task(types, "posture", "weight: 0.1\nstiffness: 1.0", model))
    for foot in ("LeftFoot", "RightFoot"):
        solver.add_contact(Contact.at_current_pose(model, foot, stiffness=damping**2 / 4.0, damping=damping))
    return solver


def test_posture_drives_a_free_floating_robot(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    solver = QPSolver(model, SolverConfig(), dt=0.005)
    task = make_task(
        task_types,
        "posture",
        "stiffness: 25.0\ntarget: {WAIST_Y: 0.3, R_ELBOW_P: -1.0, NECK_P: 0.2, L_KNEE: 1.0}",
        model,
    )
    solver.add_task(task)
    assert task.eval() > 0.3
    base0 = model.q[:7].copy()
    integrate(model, solver, 400)
    assert task.eval() < 1e-3 and task.speed() < 1e-2
    np.testing.assert_allclose(model.q[:7], base0, atol=1e-9)  # no task on the base: it stays


@pytest.mark.parametrize(
    ("backend", "damping", "drift"), [("native", 20.0, 1e-7), ("placo", 20.0, 1e-7), ("native", 0.0, 1e-4)]
)
def test_com_converges_with_fixed_feet(
    model: RobotModel, task_types: dict[str, type[Task]], backend: str, damping: float, drift: float
) -> None:
    """Without Baumgarte terms the feet drift at second order in dt (tens of µm in 2 s here)."""
    solver = _fixed_feet(model, task_types, backend, damping)
    feet0 = {f: model.frame_pose(f)[1] for f in ("LeftFoot", "RightFoot")}
    com = make_task(task_types, "com", "weight: 100\nstiffness: 20\nmove_com: [0.03, 0.02, -0.04]", model)
    solver.add_task(com)
    assert com.eval() > 0.05
    integrate(model, solver, 400)
    assert com.eval() < 1e-3
    for foot, p0 in feet0.items():
        np.testing.assert_allclose(model.frame_pose(foot)[1], p0, atol=drift, rtol=0.0, err_msg=foot)


@pytest.mark.parametrize(
    ("type_name", "yaml"),
    [
        ("transform", "surface: LeftHand\nmove: {translation: [0.1, 0.05, 0.1], rotation: [0.3, -0.2, 0.2]}"),
        (
            "transform",
            "body: R_WRIST_Y_S\nexpressed_in: local\nmove: {translation: [0.05, -0.05, 0.15], rotation: [0, 0.4, 0]}",
        ),
        ("position", "surface: RightHand\nmove: [0.15, 0.0, 0.1]"),
        ("orientation", "body: WAIST_R_S\norientation: [0.0, 0.25, 0.1]"),
    ],
)
def test_frame_tasks_converge_with_fixed_feet(
    model: RobotModel, task_types: dict[str, type[Task]], type_name: str, yaml: str
) -> None:
    solver = _fixed_feet(model, task_types)
    task = make_task(task_types, type_name, f"weight: 100\nstiffness: 30\n{yaml}", model)
    solver.add_task(task)
    assert task.eval() > 0.05
    integrate(model, solver, 400)
    assert task.eval() < 1e-3
    if type_name == "transform":
        R, p = model.frame_pose(task.frame)  # type: ignore[attr-defined]
        np.testing.assert_allclose(p, task.target_position, atol=1e-3)  # type: ignore[attr-defined]
        assert np.linalg.norm(pin.log3(task.target_rotation.T @ R)) < 1e-3  # type: ignore[attr-defined]


def test_joint_limits_hold_on_an_integrated_trajectory(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    """Posture targets beyond the limits, a stiff task: the velocity damper keeps q inside."""
    solver = _fixed_feet(model, task_types)
    names = ["R_ELBOW_P", "L_SHOULDER_R", "NECK_Y", "WAIST_P"]
    idx = [model.joint_names.index(n) for n in names]
    lo, hi = model.lower_position_limit, model.upper_position_limit
    beyond = {
        "R_ELBOW_P": lo[idx[0]] - 0.5,
        "L_SHOULDER_R": hi[idx[1]] + 0.5,
        "NECK_Y": hi[idx[2]] + 1.0,
        "WAIST_P": lo[idx[3]] - 0.5,
    }
    target = ", ".join(f"{k}: {v}" for k, v in beyond.items())
    solver.add_task(
        make_task(
            task_types,
            "posture",
            f"weight: 10\nstiffness: 100\njoints: [{', '.join(names)}]\ntarget: {{{target}}}",
            model,
            "p",
        )
    )
    margin = 0.01 * (hi - lo)  # q_s
    start = model.q[7:].copy()
    qs = integrate(model, solver, 300)
    joints = np.array([q[7:] for q in qs])
    assert np.all(joints >= lo + margin - 1e-9) and np.all(joints <= hi - margin + 1e-9)
    velocity = np.diff(joints, axis=0) / 0.005
    assert np.all(np.abs(velocity) <= model.velocity_limit + 1e-9)
    end = joints[-1]
    for name, i in zip(names, idx, strict=True):
        nearest = lo[i] if beyond[name] < lo[i] else hi[i]
        assert abs(end[i] - nearest) < 0.1 * abs(start[i] - nearest), name  # pressed towards its limit
