"""contact_acceleration: eq. 5.1–5.6 (CoM-frame ↔ world) against finite differences along a motion."""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin

from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import Task


def _plugin(task_types: dict[str, type[Task]]) -> object:
    return sys.modules[task_types["contact_acceleration"].__module__]


def _state(model: RobotModel, q: np.ndarray, v: np.ndarray) -> RobotModel:
    model.update(q, v)
    return model


def test_com_frame_accelerations_map_to_world_accelerations(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    mod = _plugin(task_types)
    rng = np.random.default_rng(3)
    q0 = model.q.copy()
    q0[7:] += rng.normal(0.0, 0.1, model.n_joints)
    q0[3:7] = pin.Quaternion(pin.exp3(rng.normal(0.0, 0.2, 3))).coeffs()
    v0 = rng.normal(0.0, 0.5, model.nv)
    qdd = rng.normal(0.0, 2.0, model.nv)
    h = 1e-5
    for surface in ("RightFoot", "LeftHand"):
        states = []
        for sign in (-1.0, 1.0):
            q = pin.integrate(model.model, q0, sign * h * v0 + 0.5 * h * h * qdd)
            states.append(mod.com_frame_state(_state(model, q, v0 + sign * h * qdd), surface))
        pddot_b = (states[1][2] - states[0][2]) / (2 * h)
        wdot_cb = (states[1][3] - states[0][3]) / (2 * h)
        m = _state(model, q0, v0)
        J, b = m.frame_jacobian(surface), m.frame_jdot_v(surface)
        a_world = J @ qdd + b  # classical acceleration of the surface frame (linear, angular)
        com_acc = m.com_jacobian() @ qdd + m.com_jdot_v()
        R = pin.Quaternion(q0[3:7]).toRotationMatrix()
        base_wdot = R @ qdd[3:6]  # d/dt (R ω_local) = R ω̇_local
        lin, ang = mod.com_frame_to_world(m, surface, pddot_b, wdot_cb, com_acc, base_wdot)
        np.testing.assert_allclose(lin, a_world[:3], atol=1e-4, rtol=1e-5, err_msg=surface)
        np.testing.assert_allclose(ang, a_world[3:], atol=1e-4, rtol=1e-5, err_msg=surface)


def test_com_frame_state_is_relative_kinematics(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    """p = R_bᵀ(p_c − c): moving the whole robot rigidly leaves the CoM-frame state unchanged."""
    mod = _plugin(task_types)
    rng = np.random.default_rng(4)
    q = model.q.copy()
    q[7:] += rng.normal(0.0, 0.1, model.n_joints)
    v = rng.normal(0.0, 0.3, model.nv)
    a = mod.com_frame_state(_state(model, q, v), "LeftFoot")
    moved = q.copy()
    moved[:3] += [0.3, -0.2, 0.1]
    moved[3:7] = (pin.Quaternion(pin.exp3(np.array([0.1, -0.3, 0.7]))) * pin.Quaternion(q[3:7])).coeffs()
    b = mod.com_frame_state(_state(model, moved, v), "LeftFoot")
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, atol=1e-10)


def test_task_tracks_the_world_target(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    """With stiffness = damping = 0 the residual is J q̈ + J̇ v − a* (an acceleration task)."""
    cls = task_types["contact_acceleration"]
    task = cls("acc", cls.Config(surface="RightFoot"), model)
    target = np.array([0.3, -0.1, 0.2, 0.5, 0.0, -0.4])
    task.set_world_acceleration(target[:3], target[3:])
    obj = task.objective()
    np.testing.assert_allclose(obj.reference, target - model.frame_jdot_v("RightFoot"), atol=1e-12)
    np.testing.assert_allclose(obj.jacobian, model.frame_jacobian("RightFoot"), atol=1e-12)
    assert obj.weights[0] == task.weight == 1e4
