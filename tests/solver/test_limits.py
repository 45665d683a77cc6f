"""The QP limits one by one: the rows each gives, and where build_qp puts them."""

from __future__ import annotations

import math

import numpy as np
import pytest
from solver_helpers import random_state, standing_solver

from fsm_balance.errors import SolverError
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.limits import Constraint, ContactWrenchLimit, FloatingBase, TorqueLimits
from fsm_balance.solver.task import Task


def test_contact_wrench_rows_are_the_pyramid_and_the_cop_rectangle() -> None:
    """Rows in order: f_z ≥ f_min, |f_x|, |f_y| ≤ (μ/√2) f_z, |τ_x| ≤ (W/2) f_z, |τ_y| ≤ (L/2) f_z."""
    c = Contact(surface="LeftFoot", size=(0.2, 0.1), friction=0.8, min_force=4.0)
    G, h = ContactWrenchLimit.of(c).constraint()
    mu = 0.8 / math.sqrt(2.0)
    expected = np.array([
        [0, 0, -1, 0, 0, 0],
        [1, 0, -mu, 0, 0, 0], [-1, 0, -mu, 0, 0, 0], [0, 1, -mu, 0, 0, 0], [0, -1, -mu, 0, 0, 0],
        [0, 0, -0.05, 1, 0, 0], [0, 0, -0.05, -1, 0, 0], [0, 0, -0.1, 0, 1, 0], [0, 0, -0.1, 0, -1, 0],
    ])
    np.testing.assert_array_equal(G, expected)
    np.testing.assert_array_equal(h, [-4.0] + [0.0] * 8)
    inside = np.array([0.3, -0.2, 10.0, 0.4, -0.9, 0.0])  # CoP (0.09, 0.04) m inside 0.1 x 0.05
    assert np.all(G @ inside <= h)
    assert np.any(G @ (inside * [1, 1, 1, 1, 1.2, 1]) > h)  # CoP x 0.108 m: outside
    G_free, _ = ContactWrenchLimit.of(Contact(surface="LeftFoot", friction=0.8, cop=False)).constraint()
    np.testing.assert_array_equal(G_free, expected[:5])
    with pytest.raises(SolverError, match="positive size"):
        ContactWrenchLimit.of(Contact(surface="LeftFoot"))


def test_torque_mode_places_each_limit(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    rng = np.random.default_rng(4)
    model.update(*random_state(model, rng, speed=0.2))
    solver = standing_solver(model, task_types, control_mode="torque")
    qp = solver.build_qp()
    nv, n = model.nv, qp.n
    columns = {c.surface: qp.layout[f"wrench/{c.surface}"] for c in solver.contacts}
    dynamics = FloatingBase.of(model, solver.contacts, columns, n)
    parts = [ContactWrenchLimit.of(c).constraint().placed(columns[c.surface], n) for c in solver.contacts]
    parts.append(TorqueLimits(model.effort_limit).constraint(dynamics))
    np.testing.assert_array_equal(qp.G, np.vstack([p.G for p in parts]))
    np.testing.assert_array_equal(qp.h, np.concatenate([p.h for p in parts]))
    np.testing.assert_array_equal(qp.A_eq[-6:], dynamics.equality().A)
    # τ = T_j x + bias_j is the inverse dynamics of (q̈, f)
    x = rng.normal(size=n)
    Tj, bias = dynamics.joints()
    tau = model.mass_matrix() @ x[:nv] + model.nonlinear_effects()
    for c in solver.contacts:
        tau -= c.local_jacobian(model).T @ x[columns[c.surface]]
    np.testing.assert_allclose(Tj @ x + bias, tau[6:], atol=1e-9)


class _Rows:
    """An extra limit: q̈_0 ≤ −1 (the base's first acceleration pushed negative)."""

    name = "push"

    def rows(self, model: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        G = np.zeros((1, model.nv))
        G[0, 0] = 1.0
        return G, np.array([-1.0])


@pytest.mark.parametrize("mode", ["position", "torque"])
def test_extra_limits_come_first_and_bind(model: RobotModel, task_types: dict[str, type[Task]], mode: str) -> None:
    solver = standing_solver(model, task_types, control_mode=mode)
    before = solver.build_qp()
    solver.add_constraint(_Rows())
    assert solver.has_constraint("push") and [c.name for c in solver.constraints] == ["push"]
    qp = solver.build_qp()
    expected = Constraint(*_Rows().rows(model)).placed(slice(0, model.nv), qp.n)
    np.testing.assert_array_equal(qp.G[:1], expected.G)
    np.testing.assert_array_equal(qp.G[1:], before.G)
    result = solver.solve()
    assert result.success and result.qdd[0] <= -1.0 + 1e-6
    solver.remove_constraint("push")
    solver.remove_constraint("push")  # removing an absent limit is a no-op
    assert not solver.has_constraint("push")
    np.testing.assert_array_equal(solver.build_qp().G, before.G)


def test_extra_limits_need_the_native_backend(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    solver = standing_solver(model, task_types, backend="placo")
    with pytest.raises(SolverError, match="native backend"):
        solver.add_constraint(_Rows())


def test_build_qp_is_pure(model: RobotModel, task_types: dict[str, type[Task]]) -> None:
    """Building twice gives the same matrices and leaves the state and the last result alone."""
    rng = np.random.default_rng(6)
    model.update(*random_state(model, rng, speed=0.2))
    solver = standing_solver(model, task_types, control_mode="torque")
    q, v, last = model.q.copy(), model.v.copy(), solver.last
    first, second = solver.build_qp(), solver.build_qp()
    for name in ("H", "g", "A_eq", "b_eq", "G", "h", "lb", "ub"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name), err_msg=name)
    np.testing.assert_array_equal(model.q, q)
    np.testing.assert_array_equal(model.v, v)
    assert solver.last is last and solver.failures == 0
