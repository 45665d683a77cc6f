"""The native QP: its matrices inspected without a solver, the qp_solver choices, failures, torque mode."""

from __future__ import annotations

import math

import numpy as np
import pytest
from solver_helpers import make_task, random_state, standing_solver

from fsm_balance.errors import SolverError
from fsm_balance.mechanics import GRAVITY_ACCELERATION
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.config import JointLimitsConfig, SolverConfig
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.native import solve_qp
from fsm_balance.solver.qp import QPSolver, passivity_torque
from fsm_balance.solver.task import Task


def test_objective_is_the_weighted_sum_of_task_normal_equations(
    model: RobotModel, task_types: dict[str, type[Task]]
) -> None:
    rng = np.random.default_rng(0)
    q, v = random_state(model, rng, speed=0.2)
    model.update(q, v)
    solver = standing_solver(model, task_types)
    solver.add_task(
        make_task(
            task_types,
            "transform",
            "surface: LeftHand\nweight: 30\ndimWeight: [1, 2, 3, 0, 1, 1]\nexpressed_in: local",
            model,
        )
    )
    qp = solver.build_qp()
    H = 1e-6 * np.eye(model.nv)
    g = np.zeros(model.nv)
    for t in solver.tasks:
        W = np.diag(t.weight * t._dim_weight)
        J, r = t.jacobian(), t.desired_acceleration() - t.jdot_v()
        H += J.T @ W @ J
        g -= J.T @ W @ r
    np.testing.assert_allclose(qp.H, H, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(qp.g, g, rtol=1e-12, atol=1e-9)
    assert qp.layout == {"qdd": slice(0, model.nv)}
    # contacts: S Rᵀ J q̈ = −S Rᵀ J̇ v, six rows per foot
    rows = []
    for c in solver.contacts:
        R = model.frame_pose(c.surface)[0]
        Rt = np.kron(np.eye(2), R.T)
        rows.append((Rt @ model.frame_jacobian(c.surface), -Rt @ model.frame_jdot_v(c.surface)))
    np.testing.assert_allclose(qp.A_eq, np.vstack([A for A, _ in rows]), atol=1e-12)
    np.testing.assert_allclose(qp.b_eq, np.concatenate([b for _, b in rows]), atol=1e-12)
    assert qp.G.shape == (0, model.nv)


def test_velocity_damper_bounds(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    """eq. 3.11–3.14 on one joint near its upper limit, moving towards it."""
    solver = QPSolver(model, SolverConfig(joint_limits=JointLimitsConfig(damper=0.5)), dt=0.005)
    i = model.joint_names.index("R_ELBOW_P")
    lo, hi, vmax = model.lower_position_limit[i], model.upper_position_limit[i], model.velocity_limit[i]
    q, v = model.q.copy(), np.zeros(model.nv)
    rng_ = hi - lo
    q[7 + i] = hi - 0.05 * rng_  # inside the interaction distance (0.1 range)
    v[6 + i] = 0.3
    model.update(q, v)
    qp = solver.build_qp()
    zeta, qi, qs, dt = 0.5, 0.1 * rng_, 0.01 * rng_, 0.005
    ub = (min(vmax, zeta * ((hi - q[7 + i]) - qs) / (qi - qs)) - 0.3) / dt
    lb = (max(-vmax, -zeta * ((q[7 + i] - lo) - qs) / (qi - qs)) - 0.3) / dt
    assert qp.ub[6 + i] == pytest.approx(ub)
    assert qp.lb[6 + i] == pytest.approx(lb)
    np.testing.assert_allclose(qp.lb[:6], -1e6)
    np.testing.assert_allclose(qp.ub[:6], 1e6)
    assert np.all(qp.lb <= qp.ub)
    off = QPSolver(model, SolverConfig(joint_limits=JointLimitsConfig(enabled=False)), dt=0.005).build_qp()
    assert off.ub[6 + i] == 1e6


def test_torque_mode_matrices(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    rng = np.random.default_rng(1)
    q, v = random_state(model, rng, speed=0.2)
    model.update(q, v)
    solver = standing_solver(model, task_types, control_mode="torque")
    qp = solver.build_qp()
    nv = model.nv
    assert qp.n == nv + 12
    assert qp.layout["wrench/LeftFoot"] == slice(nv, nv + 6)
    M, h = model.mass_matrix(), model.nonlinear_effects()
    JB = np.hstack([c.local_jacobian(model)[:, :6].T for c in solver.contacts])
    np.testing.assert_allclose(qp.A_eq[-6:], np.hstack([M[:6], -JB]), atol=1e-9)  # floating base (3.15)
    np.testing.assert_allclose(qp.b_eq[-6:], -h[:6], atol=1e-9)  # (3.16)
    n_tau = 2 * model.n_joints
    n_cone = 2 * 9
    assert qp.G.shape == (n_tau + n_cone, nv + 12)
    np.testing.assert_allclose(np.diag(qp.H)[nv:], 1e-5, rtol=1e-9)  # force regularization only


@pytest.mark.parametrize("mode", ["position", "torque"])
def test_all_qp_solvers_agree(model: RobotModel, task_types: dict[str, type[Task]], mode: str) -> None:
    rng = np.random.default_rng(2)
    q, v = random_state(model, rng, speed=0.1)
    q[:7] = model.half_sitting_q()[:7]
    q[7:] = model.half_sitting_q()[7:] + rng.normal(0, 0.02, model.n_joints)
    model.update(q, v)
    solver = standing_solver(model, task_types, control_mode=mode)
    qp = solver.build_qp()
    xs = {name: solve_qp(qp, name) for name in ("daqp", "quadprog", "proxqp", "osqp")}
    for name, x in xs.items():
        assert qp.violation(x) < (1e-5 if name == "osqp" else 1e-8), name
        tol = 1e-4 if name == "osqp" else 1e-8  # osqp (eps 1e-6, polished) is the loosest
        np.testing.assert_allclose(x[: model.nv], xs["daqp"][: model.nv], atol=tol, err_msg=name)


@pytest.mark.parametrize("backend", ["native", "placo"])
def test_failure_holds_the_previous_command(model: RobotModel, task_types: dict[str, type[Task]], backend: str) -> None:
    solver = standing_solver(model, task_types, backend=backend)
    good = solver.solve()
    assert good.success and solver.failures == 0
    # a second contact on the body carrying LeftFoot, driven 10 cm away: contradictory equalities
    body = model.module.surfaces["LeftFoot"].body
    R, p = model.frame_pose(body)
    solver.add_contact(
        Contact(surface=body, rotation=R, position=p + [0.1, 0.0, 0.0], stiffness=100.0, damping=0.0, cop=False)
    )
    bad = solver.solve()
    assert not bad.success and solver.failures == 1 and bad.message
    np.testing.assert_array_equal(bad.qdd, good.qdd)
    np.testing.assert_array_equal(bad.tau, good.tau)
    again = solver.solve()
    assert not again.success and solver.failures == 2
    np.testing.assert_array_equal(again.qdd, good.qdd)
    solver.remove_contact(body)
    assert solver.solve().success and solver.failures == 2


def test_torque_mode_solution_is_dynamically_consistent(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    """A hard lateral CoM acceleration on a slippery floor: the friction pyramids bind."""
    solver = QPSolver(model, SolverConfig(), control_mode="torque", dt=0.005)
    solver.add_task(make_task(task_types, "posture", "weight: 1\nstiffness: 10", model))
    com = make_task(task_types, "com", "weight: 1000\nstiffness: 0", model)
    com.set_target_acceleration([3.0, 2.0, 0.0])  # [m/s^2]
    solver.add_task(com)
    for foot in ("LeftFoot", "RightFoot"):
        solver.add_contact(Contact.at_current_pose(model, foot, friction=0.2))
    result = solver.solve()
    assert result.success
    M, h = model.mass_matrix(), model.nonlinear_effects()
    gen = M @ result.qdd + h
    for c in solver.contacts:
        gen -= c.local_jacobian(model).T @ result.wrenches[c.surface]
    np.testing.assert_allclose(gen[:6], 0.0, atol=1e-6)  # floating base: M_B q̈ + h_B = Σ J_Bᵀ f
    np.testing.assert_allclose(gen[6:], result.tau, atol=1e-6)  # τ is the inverse dynamics of (q̈, f)
    assert np.all(np.abs(result.tau) <= model.effort_limit + 1e-6)
    mu = 0.2 / math.sqrt(2.0)
    binding = 0
    for c in solver.contacts:
        f = result.wrenches[c.surface]
        half_l, half_w = 0.5 * c.size[0], 0.5 * c.size[1]
        assert f[2] >= -1e-7
        assert abs(f[0]) <= mu * f[2] + 1e-6 and abs(f[1]) <= mu * f[2] + 1e-6
        assert abs(f[3]) <= half_w * f[2] + 1e-6 and abs(f[4]) <= half_l * f[2] + 1e-6
        binding += int(abs(abs(f[0]) - mu * f[2]) < 1e-4 or abs(abs(f[1]) - mu * f[2]) < 1e-4)
    assert binding >= 1  # the friction constraint is active: the test means something
    ca = model.com_jacobian() @ result.qdd + model.com_jdot_v()
    assert np.linalg.norm(ca[:2]) < np.linalg.norm([3.0, 2.0]) * 0.9  # the cones cut the demand


def test_position_mode_wrenches_balance_the_base(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    solver = standing_solver(model, task_types)
    result = solver.solve()
    gen = model.mass_matrix() @ result.qdd + model.nonlinear_effects()
    for c in solver.contacts:
        gen -= c.local_jacobian(model).T @ result.wrenches[c.surface]
    np.testing.assert_allclose(gen[:6], 0.0, atol=1e-8)
    np.testing.assert_allclose(gen[6:], result.tau, atol=1e-8)
    total_fz = sum(w[2] for w in result.wrenches.values())
    assert total_fz == pytest.approx(model.mass * GRAVITY_ACCELERATION, rel=0.05)


def test_passivity_term(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    rng = np.random.default_rng(3)
    q, v = random_state(model, rng, speed=0.3)
    model.update(q, v)
    dv = rng.normal(0, 0.1, model.nv)
    expected = ((model.coriolis_matrix() + 10.0 * model.mass_matrix()) @ dv)[6:]
    np.testing.assert_allclose(passivity_torque(model, v + dv, 10.0), expected, atol=1e-10)
    np.testing.assert_allclose(passivity_torque(model, v, 10.0), 0.0, atol=1e-12)
    solver = standing_solver(model, task_types, control_mode="torque", passivity_gain=10.0)
    result = solver.solve()
    np.testing.assert_allclose(
        solver.torque_command(q, v, result.qdd, result, v + dv), result.tau + expected, atol=1e-9
    )
    with pytest.raises(SolverError):
        solver.torque_command(q + 0.1, v, result.qdd, result, v)


def test_facade_bookkeeping(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    solver = standing_solver(model, task_types)
    assert [t.name for t in solver.tasks] == ["posture", "com"]
    with pytest.raises(SolverError, match="already"):
        solver.add_task(solver.tasks[0])
    solver.remove_task("com")
    with pytest.raises(SolverError, match="no task"):
        solver.remove_task("com")

    class Spec:  # an mc_rtc-like contact spec, as states declare them
        robot_surface = "LeftHand"
        env_surface = "table"
        dof = (0.0, 0.0, 1.0, 1.0, 1.0, 1.0)
        friction = 0.5

    contact = solver.add_contact(Spec())
    assert contact.surface == "LeftHand" and contact.env_surface == "table" and contact.n_constrained == 4
    assert solver.has_contact("LeftHand")
    solver.remove_contact(Spec())
    with pytest.raises(SolverError):
        solver.remove_contact("LeftHand")
    with pytest.raises(SolverError):
        QPSolver(model, SolverConfig(), dt=0.0)
    with pytest.raises(SolverError):
        Contact(surface="LeftFoot", dof=(1, 1, 1, 1, 1, 0.5))
