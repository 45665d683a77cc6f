"""The constrained balance law (eq. C.1–C.2): wrench map, held response, projection, closed loop."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate as sint
from compliance_helpers import central_jacobian
from qpsolvers import solve_qp

from fsm_balance.compliance import ReducedModel, TradeOff, input_weights, lqr_solve, state_weights
from fsm_balance.compliance.constrained import (
    ConstrainedConfig,
    ConstrainedLqr,
    Constraint,
    ContactLimits,
    cost_hessian,
    project,
)
from fsm_balance.compliance.constrained_predict import held_response
from fsm_balance.compliance.constrained_sim import Push, Trajectory, TwoFeet, simulate
from fsm_balance.compliance.constrained_wrench import sole_wrench_map, sole_wrenches
from fsm_balance.errors import ModelError

HALF = (0.126, 0.05)  # JVRC-1 sole half extents [m] (0.252 x 0.100 m soles)
LIMITS = ContactLimits(friction=0.7, half_extents=HALF, min_force=10.0)
Q_COM = (1e6, 3e4, 300.0, 3000.0)  # compliant_standing.yaml's Q
Q_C = (2.7e7, 3.3e4, 1.1e4, 1.5e4)
P_INPUT = 0.7
DURATION = 1.0  # [s] of closed loop after the push starts at 0.05 s
ROW_TOL = 1e-5  # [N or N m]: DAQP's primal tolerance (1e-6) on rows of order one


@pytest.fixture(scope="module")
def feet() -> ReducedModel:
    return TwoFeet().model()


@pytest.fixture(scope="module")
def design(feet: ReducedModel) -> tuple[np.ndarray, ConstrainedLqr]:
    """(K, constrained law) for the two-foot model, W = 0."""
    tr = TradeOff(feet)
    P = input_weights(P_INPUT, 2)
    sol = lqr_solve(tr.A_y, tr.B_y, tr.Q_y(state_weights(Q_COM, [Q_C] * 2)), P)
    return sol.K, ConstrainedLqr(feet, sol, P, [LIMITS] * 2, tr)


def _rows_hold(law: ConstrainedLqr, predicted: np.ndarray) -> float:
    """Largest value of G_i w − h_i over horizon points and contacts (≤ 0: all admissible)."""
    G, h = LIMITS.cone()
    return max(float((G @ w - h).max()) for w in predicted.reshape(-1, 6))


def test_sole_wrench_map_matches_finite_differences(model: ReducedModel) -> None:
    w_ref, L = sole_wrench_map(model)
    x0 = np.zeros(model.nx)
    np.testing.assert_allclose(sole_wrenches(model, x0).ravel(), w_ref, atol=1e-9 * np.abs(w_ref).max())
    numeric = central_jacobian(lambda x: sole_wrenches(model, x).ravel(), x0)
    assert np.abs(L - numeric).max() <= 1e-6 * np.abs(L).max()


def test_held_response_integrates_the_linear_model(feet: ReducedModel) -> None:
    A, B = feet.linearize()
    rng = np.random.default_rng(0)
    x0, u = rng.normal(size=feet.nx) * 1e-2, rng.normal(size=feet.nu)
    tau = 0.05
    ode = sint.solve_ivp(lambda _t, x: A @ x + B @ u, (0.0, tau), x0, rtol=1e-11, atol=1e-13)
    Phi, Gam = held_response(A, B, tau)
    np.testing.assert_allclose(Phi @ x0 + Gam @ u, ode.y[:, -1], rtol=1e-8, atol=1e-10)


def test_inactive_rows_return_the_lqr_command_exactly(feet: ReducedModel, design: tuple) -> None:
    K, law = design
    x = np.zeros(feet.nx)
    x[0] = 2e-3  # a 2 mm CoM offset: the LQR keeps every wrench admissible
    u_lqr = -K @ x
    cmd = law.command(x, u_lqr)
    assert cmd.status == "inactive" and cmd.violation == 0.0
    assert np.array_equal(cmd.u, u_lqr)
    assert _rows_hold(law, law.predict(x, u_lqr)) < 0.0


def _tipping_state(model: ReducedModel) -> np.ndarray:
    """Left foot pitched 0.07 rad toe-down (CoP 11 of 12.6 cm out) and turning on at 1 rad/s."""
    x = np.zeros(model.nx)
    x[12 + 4] = 0.07  # Θ_y of the left foot relative to the base
    x[12 + 10] = 1.0  # its angular velocity about y [rad/s]
    return x


def test_feasible_projection_keeps_every_predicted_wrench_admissible(feet: ReducedModel, design: tuple) -> None:
    K, law = design
    x = _tipping_state(feet)
    u_lqr = -K @ x
    assert _rows_hold(law, law.predict(x, u_lqr)) > 1.0  # the plain LQR would leave the sole
    cmd = law.command(x, u_lqr)
    assert cmd.status == "optimal" and cmd.violation <= ROW_TOL
    assert _rows_hold(law, law.predict(x, cmd.u)) <= ROW_TOL


def test_projection_is_the_weighted_least_squares_optimum(feet: ReducedModel, design: tuple) -> None:
    """Against an independent solver (quadprog) on min (u − u_lqr)ᵀH(u − u_lqr), G u ≤ h."""
    K, law = design
    x = _tipping_state(feet)
    u_lqr = -K @ x
    c = law.constraint(x)
    reference = solve_qp(2.0 * law.H, -2.0 * law.H @ u_lqr, c.G, c.h, solver="quadprog")
    np.testing.assert_allclose(law.command(x, u_lqr).u, reference, rtol=1e-5, atol=1e-6)


def test_measured_wrench_replaces_the_models_offset(feet: ReducedModel, design: tuple) -> None:
    _, law = design
    x = _tipping_state(feet)
    model_rows = law.constraint(x)
    given = law.constraint(x, sole_wrenches(feet, np.zeros(feet.nx)) + (law.L @ x).reshape(2, 6))
    np.testing.assert_allclose(given.h, model_rows.h, rtol=0, atol=1e-9)
    heavier = law.constraint(x, law.wrench_now(x) + np.tile([0, 0, 50.0, 0, 0, 0], 2))
    assert (heavier.h >= model_rows.h - 1e-9).all()  # more normal force: no row gets tighter
    assert (heavier.h > model_rows.h + 1.0).any()


def test_cone_rows_are_feasible_even_far_from_the_reference(feet: ReducedModel, design: tuple) -> None:
    """A held downward push raises every predicted f_z and the cone widens with f_z: (C.2) is
    feasible for any state, so the soft fallback is a numerical safety net only."""
    K, law = design
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = rng.normal(size=feet.nx) * np.tile([0.01, 0.02, 0.1, 0.5], feet.nx // 12).repeat(3)
        cmd = law.command(x, -K @ x)
        assert cmd.status in ("inactive", "optimal") and cmd.violation <= ROW_TOL


def test_infeasible_rows_are_softened_not_refused(design: tuple) -> None:
    """Contradictory rows u₀ ≤ −1, u₀ ≥ 1 (and a feasible one): the least violating command."""
    _, law = design
    G = np.zeros((3, law.H.shape[0]))
    G[0, 0], G[1, 0], G[2, 1] = 1.0, -1.0, 1.0
    u_lqr = np.full(law.H.shape[0], 0.5)
    cmd = project(law.H, Constraint(G, np.array([-1.0, -1.0, 0.2])), u_lqr)
    assert cmd.status == "softened" and np.isfinite(cmd.u).all()
    assert cmd.u[0] == pytest.approx(0.0, abs=1e-4)  # the violation split evenly
    assert cmd.violation == pytest.approx(1.0, rel=1e-4)
    # the satisfiable row holds but for the quadratic slack's give, softness × its multiplier:
    assert cmd.u[1] - 0.2 <= 1e-6 * law.H[1, 1] * (u_lqr[1] - 0.2)


def test_discrete_cost_is_the_bellman_q_function_hessian(feet: ReducedModel) -> None:
    """T = dt: H = P + B_dᵀ X B_d (eq. 5.13), whose minimiser without rows is the discrete LQR."""
    tr = TradeOff(feet)
    P = input_weights(P_INPUT, 2)
    dt = 0.005
    sol = lqr_solve(tr.A_y, tr.B_y, tr.Q_y(state_weights(Q_COM, [Q_C] * 2)), P, "discrete", dt)
    B_d = tr.B_y * dt
    H = cost_hessian(tr.A_y, tr.B_y, sol.X, P, dt, "discrete", dt)
    np.testing.assert_allclose(H, P + B_d.T @ sol.X @ B_d, rtol=1e-12, atol=1e-12 * np.abs(H).max())


def test_continuous_cost_tends_to_p_plus_t_btxb(feet: ReducedModel, design: tuple) -> None:
    """Γ(T) = B T + O(T²): H − P = T BᵀXB to first order in T."""
    tr = TradeOff(feet)
    P = input_weights(P_INPUT, 2)
    sol = lqr_solve(tr.A_y, tr.B_y, tr.Q_y(state_weights(Q_COM, [Q_C] * 2)), P)
    T = 1e-5
    first_order = T * tr.B_y.T @ sol.X @ tr.B_y
    excess = cost_hessian(tr.A_y, tr.B_y, sol.X, P, T) - P
    assert np.abs(excess - first_order).max() <= 1e-3 * np.abs(first_order).max()
    _, law = design
    assert np.linalg.eigvalsh(law.H).min() >= np.diag(P).min() * (1.0 - 1e-12)  # H ⪰ P ≻ 0


def test_bad_configuration_is_an_error(feet: ReducedModel, design: tuple) -> None:
    _, law = design
    with pytest.raises(ModelError, match="horizon"):
        ConstrainedConfig(horizon=(0.01, -0.02))
    with pytest.raises(ModelError, match="positive dt"):
        cost_hessian(law.H, law.H, law.H, 1.0, 0.01, "discrete")
    with pytest.raises(ModelError, match="one ContactLimits per contact"):
        ConstrainedLqr(feet, lqr_solve(*feet.linearize(), np.eye(feet.nx), 1.0), 1.0, [LIMITS])


def _law_pair(design: tuple) -> tuple:
    K, law = design
    return (lambda x, _w: -K @ x), (lambda x, _w: law.command(x, -K @ x).u)


def _excursion(run: Trajectory) -> float:
    """Peak CoP distance beyond the nearest sole edge [m] (negative: always inside)."""
    cop = run.cop()
    return float(max((np.abs(cop[..., 0]) - HALF[0]).max(), (np.abs(cop[..., 1]) - HALF[1]).max()))


@pytest.fixture(scope="module")
def sagittal(feet: ReducedModel, design: tuple) -> tuple[Trajectory, Trajectory]:
    plain, constrained = _law_pair(design)
    push = Push((180.0, 0.0, 0.0))
    return simulate(feet, plain, push, duration=DURATION), simulate(feet, constrained, push, duration=DURATION)


@pytest.fixture(scope="module")
def lateral(feet: ReducedModel, design: tuple) -> tuple[Trajectory, Trajectory]:
    plain, constrained = _law_pair(design)
    push = Push((0.0, 160.0, 0.0))
    return simulate(feet, plain, push, duration=DURATION), simulate(feet, constrained, push, duration=DURATION)


def test_sagittal_push_keeps_the_cop_nearer_the_sole(sagittal: tuple[Trajectory, Trajectory]) -> None:
    plain, constrained = sagittal
    assert _excursion(plain) > 0.0  # the plain LQR's CoP leaves the sole (toe)
    assert _excursion(constrained) < 0.5 * _excursion(plain)
    assert np.abs(constrained.x[-1, 0:3]).max() < np.abs(constrained.x[:, 0:3]).max()  # recovering


def test_lateral_push_shifts_normal_force_between_the_feet(lateral: tuple[Trajectory, Trajectory]) -> None:
    plain, constrained = lateral
    split = [np.abs(r.wrench[:, 0, 2] - r.wrench[:, 1, 2]).max() for r in (plain, constrained)]
    assert _excursion(plain) > 0.0  # both soles roll past their side edge
    assert split[1] > split[0]  # more load moved from one foot to the other
    assert _excursion(constrained) < 0.5 * _excursion(plain)
    assert constrained.wrench[..., 2].min() >= LIMITS.min_force - ROW_TOL
