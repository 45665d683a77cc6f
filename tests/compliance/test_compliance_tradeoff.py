"""z^Δ, M and the trade-off TradeOff (SPEC §5)."""

from __future__ import annotations

import numpy as np
import pytest
from compliance_helpers import central_jacobian, random_model

from fsm_balance.compliance import (
    ContactModel,
    ReducedModel,
    TradeOff,
    TradeOffError,
    lqr_gain,
    state_weights,
    z_delta_from_wrenches_on_environment,
    z_delta_from_wrenches_on_robot,
    z_delta_of_state,
)
from fsm_balance.errors import ModelError


def test_force_jacobian_matches_finite_differences(model: ReducedModel) -> None:
    M = model.force_jacobian()
    numeric = central_jacobian(lambda x: z_delta_of_state(model, x), np.zeros(model.nx))
    err = np.abs(M - numeric).max()
    assert err <= 1e-6 * np.abs(M).max(), err


def test_force_jacobian_is_identity_like_on_contact_pose_rows(model: ReducedModel) -> None:
    """z is displacement-like: pushing a contact into its spring raises z by as much."""
    M = model.force_jacobian()
    for i, c in enumerate(model.contacts):
        o = 12 + 12 * i
        np.testing.assert_allclose(M[o : o + 3, o : o + 3], np.eye(3), atol=1e-12)
        if np.abs(c.Ktp).max() > 0:
            np.testing.assert_allclose(M[o + 3 : o + 6, o + 3 : o + 6], np.eye(3), atol=0.1)
        else:  # point contact: no moment signal
            assert not M[o + 3 : o + 6].any()
    assert not M[:12].any()


def test_z_from_measured_wrenches_signs() -> None:
    model = random_model(4, 3)
    rng = np.random.default_rng(0)
    x = rng.normal(size=model.nx) * 0.01
    forces, moments = model.wrenches(x)
    R = model.state(x).R
    z_robot = z_delta_from_wrenches_on_robot(model, R, forces, moments)
    z_env = z_delta_from_wrenches_on_environment(model, R, -forces, -moments)
    np.testing.assert_array_equal(z_robot, z_env)
    f_ref, t_ref = model.reference_wrenches()
    assert not z_delta_from_wrenches_on_robot(model, R, f_ref, t_ref).any()
    # pressing harder on the environment (more force ON the environment) gives a positive z
    push = f_ref.copy()
    push[0] -= 10.0 * (R @ np.array([1.0, 0.0, 0.0]))  # robot feels -10 N along base x
    z = z_delta_from_wrenches_on_robot(model, R, push, t_ref)
    assert z[12] > 0.0
    with pytest.raises(ModelError, match="shape"):
        z_delta_from_wrenches_on_robot(model, R, forces[:2], moments)


def test_zero_weights_give_back_plain_state_feedback_exactly() -> None:
    model = random_model(8, 3)
    tr = TradeOff(model, w_force=[0.0] * 3, w_moment=[[0.0, 0.0, 0.0]] * 3)
    A, B = model.linearize()
    Q = state_weights((1e4, 1.0, 300.0, 1.0), [(1e4, 1.0, 300.0, 1.0)] * 3)
    assert np.array_equal(tr.N, np.eye(model.nx))
    assert np.array_equal(tr.A_y, A) and np.array_equal(tr.B_y, B) and np.array_equal(tr.Q_y(Q), Q)
    x = np.random.default_rng(1).normal(size=model.nx)
    z = np.random.default_rng(2).normal(size=model.nx)
    assert np.array_equal(tr.y(x, z), x)
    K_plain = lqr_gain(A, B, Q, 1.0, use_cache=False)
    K_y = lqr_gain(tr.A_y, tr.B_y, tr.Q_y(Q), 1.0, use_cache=False)
    assert np.array_equal(K_y @ tr.y(x, z), K_plain @ x)


def test_nonzero_weights_are_a_change_of_coordinates_in_the_nominal_model() -> None:
    """K_y N = K: with z = M x the trade-off leaves the nominal closed loop unchanged."""
    model = random_model(9, 2)
    Q = state_weights((1e3, 10.0, 100.0, 10.0), [(1e4, 10.0, 300.0, 10.0)] * 2)
    tr = TradeOff(model, w_force=[0.75, [0.2, 0.5, 0.9]], w_moment=[0.75, 0.3])
    A, B = model.linearize()
    K = lqr_gain(A, B, Q, 1.0, use_cache=False)
    K_y = lqr_gain(tr.A_y, tr.B_y, tr.Q_y(Q), 1.0, use_cache=False)
    np.testing.assert_allclose(K_y @ tr.N, K, rtol=0, atol=1e-8 * np.abs(K).max())
    x = np.random.default_rng(3).normal(size=model.nx)
    np.testing.assert_allclose(tr.y(x, tr.M @ x), tr.N @ x, atol=1e-12)
    uniform = TradeOff(model, w_force=0.4, w_moment=0.6)
    np.testing.assert_array_equal(np.diag(uniform.W)[12:24], [0.4] * 3 + [0.6] * 3 + [0.0] * 6)


@pytest.mark.parametrize(
    ("w_force", "w_moment", "match"),
    [
        ([1.0, 0.0], None, "w_force of contact 'c0', axis x is 1.0"),
        ([0.0, [0.2, -0.1, 0.3]], None, "w_force of contact 'c1', axis y is -0.1"),
        (None, [0.0, [0.2, 0.1, np.nan]], "w_moment of contact 'c1', axis z is nan"),
        ([0.5], None, "one entry per contact"),
    ],
)
def test_weights_outside_unit_interval_are_rejected(w_force: list, w_moment: list, match: str) -> None:
    model = random_model(10, 2)
    with pytest.raises(ModelError, match=match.replace("(", r"\(")):
        TradeOff(model, w_force=w_force, w_moment=w_moment)


def test_badly_conditioned_N_names_contact_and_axis() -> None:
    """A point contact has no moment signal (M = 0 there): w_moment → 1 makes N singular."""
    contacts = [
        ContactModel(position=[0.0, -0.1, -0.8], orientation=np.eye(3), Kfp=3e4, Ktp=500.0,
                     force=[0.0, 0.0, 250.0], name="left"),
        ContactModel(position=[0.0, 0.1, -0.8], orientation=np.eye(3), Kfp=3e4,
                     force=[0.0, 0.0, 240.0], name="right_point"),
    ]  # fmt: skip
    model = ReducedModel(50.0, np.diag([3.0, 3.0, 1.0]), contacts)
    TradeOff(model, w_moment=[0.5, [0.0, 0.999, 0.0]])  # fine: N block = diag(1, 0.001, 1)
    with pytest.raises(TradeOffError, match="contact 'right_point'.*moment block, axis y") as info:
        TradeOff(model, w_moment=[0.5, [0.0, 1.0 - 1e-9, 0.0]])
    assert (info.value.contact, info.value.kind, info.value.axis) == ("right_point", "moment", "y")
    assert isinstance(info.value, ModelError)
