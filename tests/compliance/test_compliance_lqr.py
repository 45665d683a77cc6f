"""lqr_gain against scipy, its cache and its fallback (SPEC §6)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from compliance_helpers import random_model

from fsm_balance.compliance import (
    LqrError,
    TradeOff,
    cache_info,
    clear_cache,
    input_weights,
    lqr_gain,
    lqr_solve,
    state_weights,
)
from fsm_balance.compliance.demo import build_models
from fsm_balance.errors import ModelError

REL = 1e-8
Q_BLOCK = (1e4, 1.0, 300.0, 1.0)


def _problem(n_contacts: int, w: float) -> tuple[np.ndarray, ...]:
    """The thesis' 3-contact case (48 states) or a 2-contact random one (36), transformed by W."""
    model = build_models()[0] if n_contacts == 3 else random_model(21, n_contacts, point_contact=False)
    tr = TradeOff(model, [w] * n_contacts, [w] * n_contacts)
    Q = tr.Q_y(state_weights(Q_BLOCK, [Q_BLOCK] * n_contacts))
    return tr.A_y, tr.B_y, Q, input_weights(1.0, n_contacts)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.mark.parametrize("n_contacts", [2, 3])
@pytest.mark.parametrize("w", [0.0, 0.75])
def test_continuous_matches_scipy(n_contacts: int, w: float) -> None:
    A, B, Q, P = _problem(n_contacts, w)
    sol = lqr_solve(A, B, Q, P, "continuous", use_cache=False)
    X = sla.solve_continuous_are(A, B, Q, P)
    assert sol.method == "sda"
    assert _rel(sol.X, X) < REL
    assert _rel(sol.K, np.linalg.solve(P, B.T @ X)) < REL
    assert np.linalg.eigvals(A - B @ sol.K).real.max() < 0.0


@pytest.mark.parametrize("n_contacts", [2, 3])
@pytest.mark.parametrize("dt", [0.002, 0.005])
def test_discrete_matches_scipy(n_contacts: int, dt: float) -> None:
    A, B, Q, P = _problem(n_contacts, 0.75)
    sol = lqr_solve(A, B, Q, P, "discrete", dt, use_cache=False)
    Ad, Bd = np.eye(A.shape[0]) + A * dt, B * dt
    X = sla.solve_discrete_are(Ad, Bd, Q, P)
    K = np.linalg.solve(P + Bd.T @ X @ Bd, Bd.T @ X @ Ad)
    assert sol.method == "sda"
    assert _rel(sol.X, X) < REL
    assert _rel(sol.K, K) < REL
    assert np.abs(np.linalg.eigvals(Ad - Bd @ sol.K)).max() < 1.0


def test_random_systems_match_scipy() -> None:
    rng = np.random.default_rng(0)
    for n, m in [(6, 2), (12, 4), (20, 3)]:
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, m))
        C = rng.normal(size=(n, n))
        Q = C @ C.T / n
        P = np.diag(rng.uniform(0.5, 2.0, size=m))
        K = lqr_gain(A, B, Q, P, use_cache=False)
        X = sla.solve_continuous_are(A, B, Q, P)
        assert _rel(K, np.linalg.solve(P, B.T @ X)) < REL
        Kd = lqr_gain(A, B, Q, P, "discrete", 0.01, use_cache=False)
        Ad, Bd = np.eye(n) + 0.01 * A, 0.01 * B
        Xd = sla.solve_discrete_are(Ad, Bd, Q, P)
        assert _rel(Kd, np.linalg.solve(P + Bd.T @ Xd @ Bd, Bd.T @ Xd @ Ad)) < REL


def test_cache_hits_and_misses() -> None:
    A, B, Q, P = _problem(2, 0.5)
    clear_cache()
    K1 = lqr_gain(A, B, Q, P)
    assert (cache_info().hits, cache_info().misses, cache_info().size) == (0, 1, 1)
    K2 = lqr_gain(A.copy(), B.copy(), Q.copy(), P.copy())
    assert (cache_info().hits, cache_info().misses) == (1, 1)
    assert np.array_equal(K1, K2) and not K2.flags.writeable
    Q2 = Q.copy()
    Q2[0, 0] *= 1.0 + 1e-12  # any change of the bytes is a new problem
    lqr_gain(A, B, Q2, P)
    lqr_gain(A, B, Q, P, "discrete", 0.002)
    lqr_gain(A, B, Q, P, "discrete", 0.005)
    lqr_gain(A, B, Q, P, "discrete", 0.002)
    assert (cache_info().hits, cache_info().misses, cache_info().size) == (2, 4, 4)
    lqr_gain(A, B, Q, P, use_cache=False)
    assert (cache_info().hits, cache_info().misses) == (2, 4)
    clear_cache()
    assert cache_info() == type(cache_info())(0, 0, 0, cache_info().maxsize)


def test_fallback_to_scipy_warns_and_is_right() -> None:
    A, B, Q, P = _problem(2, 0.0)
    with pytest.warns(RuntimeWarning, match="falling back to scipy"):
        sol = lqr_solve(A, B, Q, P, "continuous", use_cache=False, max_iter=1)
    assert sol.method == "scipy"
    assert _rel(sol.X, sla.solve_continuous_are(A, B, Q, P)) < REL


def test_unstabilisable_system_is_an_error() -> None:
    A = np.diag([1.0, -1.0])  # the unstable mode is not actuated
    B = np.array([[0.0], [1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        with pytest.raises(LqrError, match="no stabilising"):
            lqr_gain(A, B, np.eye(2), 1.0, use_cache=False)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(P=0.0), "positive definite"),
        (dict(Q=-np.eye(2)), "semidefinite"),
        (dict(Q=np.array([[1.0, 2.0], [0.0, 1.0]])), "symmetric"),
        (dict(form="discrete"), "positive dt"),
        (dict(form="hybrid"), "form"),
        (dict(B=np.ones((3, 1))), "shapes"),
    ],
)
def test_bad_inputs(kwargs: dict, match: str) -> None:
    args = dict(A=-np.eye(2), B=np.ones((2, 1)), Q=np.eye(2), P=1.0, form="continuous", dt=None)
    args.update(kwargs)
    with pytest.raises(LqrError, match=match):
        lqr_gain(**args, use_cache=False)  # type: ignore[arg-type]


def test_block_weights_follow_the_state_ordering() -> None:
    Q = state_weights((1.0, 2.0, [3.0, 4.0, 5.0], 6.0), [(7.0, 8.0, 9.0, 10.0), (11.0, 12.0, 13.0, [14.0, 15.0, 16.0])])
    expected = [1] * 3 + [2] * 3 + [3, 4, 5] + [6] * 3 + [7] * 3 + [8] * 3 + [9] * 3 + [10] * 3
    expected += [11] * 3 + [12] * 3 + [13] * 3 + [14, 15, 16]
    np.testing.assert_array_equal(np.diag(Q), expected)
    np.testing.assert_array_equal(np.diag(input_weights([1, 2, 3, 4, 5, 6], 2)), [1, 2, 3, 4, 5, 6] * 2)
    with pytest.raises(ModelError, match="non-negative"):
        state_weights((1.0, -2.0, 3.0, 4.0), [])
    with pytest.raises(ModelError, match="positive"):
        input_weights(0.0, 1)
