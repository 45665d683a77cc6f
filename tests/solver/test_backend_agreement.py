"""native and placo give the same q̈ (and, in torque mode, the same wrenches) on the same problem.

Stated tolerance: |q̈_native − q̈_placo|∞ ≤ 1e-4 [m/s², rad/s²] on problems whose |q̈|∞ is 1–15
(measured: ~1e-5, from the two regularizations: native 1e-6‖q̈‖², PlaCo 1e-8 on the variables
left after eliminating the equalities); wrenches and τ ≤ 1e-3 N / N.m (measured ~1e-4). Joint limits must be inactive:
PlaCo uses its own limit formulation, not the thesis' velocity damper.
"""

from __future__ import annotations

import numpy as np
import pytest
from solver_helpers import make_task, standing_solver

from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.qp import SolveResult
from fsm_balance.solver.task import Task

QDD_TOL = 1e-4
WRENCH_TOL = 1e-3


def _problem(model: RobotModel, types: dict[str, type[Task]], backend: str, mode: str, rich: bool) -> SolveResult:
    solver = standing_solver(model, types, backend=backend, control_mode=mode)
    if rich:
        solver.remove_contact("RightFoot")
        solver.add_contact(
            Contact.at_current_pose(
                model, "RightFoot", dof=(1, 1, 0, 0, 1, 1), stiffness=10.0, damping=5.0, friction=0.3
            )
        )
        solver.add_task(
            make_task(
                types,
                "transform",
                "surface: LeftHand\nweight: 50\nstiffness: 30\nexpressed_in: local\n"
                "dimWeight: [1, 2, 0, 1, 1, 3]\nmove: {translation: [0.1, 0.05, 0.1], rotation: [0.3, 0, 0.2]}",
                model,
                "hand",
            )
        )
        solver.add_task(
            make_task(
                types,
                "posture",
                "weight: 3\njoints: [WAIST_P, WAIST_Y, NECK_P]\njointWeights: {WAIST_P: 4}\ntarget: {WAIST_P: 0.3}",
                model,
                "torso",
            )
        )
        solver.add_task(
            make_task(
                types,
                "orientation",
                "body: PELVIS_S\nweight: 20\nstiffness: 5\norientation: [0.05, 0, 0]",
                model,
                "pelvis",
            )
        )
        solver.add_task(
            make_task(
                types,
                "position",
                "body: R_WRIST_Y_S\nweight: 10\nmove: [0, -0.05, 0.05]\ndimWeight: [1, 0, 1]",
                model,
                "wrist",
            )
        )
        next(t for t in solver.tasks if t.name == "com").set_target_acceleration([1.0, 0.5, 0.0])
    rng = np.random.default_rng(1)
    q, v = model.q.copy(), rng.normal(0.0, 0.3, model.nv)
    q[7:] += rng.normal(0.0, 0.05, model.n_joints)
    model.update(q, v)
    result = solver.solve()
    assert result.success, result.message
    return result


@pytest.mark.parametrize("rich", [False, True], ids=["standing", "rich"])
@pytest.mark.parametrize("mode", ["position", "torque"])
def test_native_and_placo_agree(module: object, task_types: dict[str, type[Task]], mode: str, rich: bool) -> None:
    native = _problem(RobotModel(module), task_types, "native", mode, rich)  # type: ignore[arg-type]
    placo = _problem(RobotModel(module), task_types, "placo", mode, rich)  # type: ignore[arg-type]
    assert np.abs(native.qdd).max() > 1.0  # a non-trivial problem
    np.testing.assert_allclose(placo.qdd, native.qdd, atol=QDD_TOL, rtol=0.0)
    np.testing.assert_allclose(placo.tau, native.tau, atol=WRENCH_TOL, rtol=0.0)
    assert placo.wrenches.keys() == native.wrenches.keys()
    for surface, w in native.wrenches.items():
        np.testing.assert_allclose(placo.wrenches[surface], w, atol=WRENCH_TOL, rtol=0.0, err_msg=surface)


def _measured_problem(model: RobotModel, types: dict[str, type[Task]], backend: str) -> tuple[SolveResult, dict[str, np.ndarray]]:
    """Torque mode, both feet free (dof 0) with known wrenches, as CompliantBalance runs it."""
    solver = standing_solver(model, types, backend=backend, control_mode="torque")
    measured = {"LeftFoot": np.array([3.0, -2.0, 290.0, 1.5, 4.0, 0.2]), "RightFoot": np.array([-1.0, 2.5, 320.0, -2.0, 6.0, -0.1])}
    for foot, w in measured.items():
        c = solver.contact(foot)
        c.set_dof((0.0,) * 6)
        c.measured_wrench = w
    solver.add_task(make_task(types, "transform", "surface: LeftFoot\nweight: 1000\nstiffness: 0\ndamping: 0", model, "lf"))
    solver.add_task(make_task(types, "transform", "surface: RightFoot\nweight: 1000\nstiffness: 0\ndamping: 0", model, "rf"))
    rng = np.random.default_rng(2)
    q, v = model.q.copy(), rng.normal(0.0, 0.2, model.nv)
    model.update(q, v)
    result = solver.solve()
    assert result.success, result.message
    return result, measured


def test_measured_wrench_contacts_agree_and_balance_the_base(module: object, task_types: dict[str, type[Task]]) -> None:
    native, measured = _measured_problem(RobotModel(module), task_types, "native")  # type: ignore[arg-type]
    model = RobotModel(module)  # type: ignore[arg-type]
    placo, _ = _measured_problem(model, task_types, "placo")
    np.testing.assert_allclose(placo.qdd, native.qdd, atol=QDD_TOL, rtol=0.0)
    np.testing.assert_allclose(placo.tau, native.tau, atol=WRENCH_TOL, rtol=0.0)
    for foot, w in measured.items():
        np.testing.assert_array_equal(native.wrenches[foot], w)
    # the floating base is driven by the known wrenches: M_B q̈ + h_B = Σ J_Bᵀ f_measured
    generalized = model.mass_matrix() @ native.qdd + model.nonlinear_effects()
    for foot, w in measured.items():
        generalized -= Contact.at_current_pose(model, foot).local_jacobian(model).T @ w
    np.testing.assert_allclose(generalized[:6], 0.0, atol=1e-6)
    np.testing.assert_allclose(generalized[6:], native.tau, atol=1e-6)
