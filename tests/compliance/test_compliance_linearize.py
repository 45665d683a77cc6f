"""Analytic A, B against central finite differences of the nonlinear model (SPEC §4)."""

from __future__ import annotations

import numpy as np
import pytest
from compliance_helpers import central_jacobian, random_model

from fsm_balance.compliance import ContactModel, ReducedModel
from fsm_balance.compliance.so3 import exp_so3, theta

REL = 1e-6


def _orientation_slots(model: ReducedModel) -> list[int]:
    return [3] + [12 + 12 * i + 3 for i in range(model.n_contacts)]


def exp_map_jacobian(model: ReducedModel, u: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """FD of the dynamics where every orientation is perturbed by R ← exp(±h e_k) R*, then charted."""
    x0 = np.zeros(model.nx)
    slots = _orientation_slots(model)
    cols = []
    for k in range(model.nx):
        xs = []
        for sign in (1.0, -1.0):
            x = x0.copy()
            slot = next((s for s in slots if s <= k < s + 3), None)
            if slot is None:
                x[k] = sign * h
            else:
                x[slot : slot + 3] = theta(exp_so3(sign * h * np.eye(3)[k - slot]))
            xs.append(model.dynamics(x, u))
        cols.append((xs[0] - xs[1]) / (2.0 * h))
    return np.stack(cols, axis=1)


def assert_close(analytic: np.ndarray, numeric: np.ndarray) -> None:
    scale = np.abs(analytic).max()
    err = np.abs(analytic - numeric)
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= REL * scale, f"max error {err.max():.3g} at {worst} (scale {scale:.3g})"


def test_A_matches_finite_differences(model: ReducedModel) -> None:
    A, _ = model.linearize()
    assert_close(A, exp_map_jacobian(model, np.zeros(model.nu)))


def test_A_matches_finite_differences_in_error_coordinates(model: ReducedModel) -> None:
    A, _ = model.linearize()
    u0 = np.zeros(model.nu)
    assert_close(A, central_jacobian(lambda x: model.dynamics(x, u0), np.zeros(model.nx)))


def test_B_matches_finite_differences(model: ReducedModel) -> None:
    _, B = model.linearize()
    x0 = np.zeros(model.nx)
    numeric = central_jacobian(lambda u: model.dynamics(x0, u), np.zeros(model.nu))
    assert np.abs(B - numeric).max() <= 1e-9
    assert not B[:12].any()


def test_reference_is_not_an_equilibrium_in_these_cases(model: ReducedModel) -> None:
    """The FD tests above run where f(x*) ≠ 0, so the δ(J⁻¹)τ* and S(f*)S(r) terms matter."""
    xdot = model.dynamics(np.zeros(model.nx), np.zeros(model.nu))
    assert np.abs(xdot[6:12]).max() > 1.0


@pytest.mark.parametrize("seed", range(3))
def test_rotated_base_and_point_contacts_edge_cases(seed: int) -> None:
    """Two point contacts (Ktp = Ktd = 0) and an edge contact with semidefinite Ktp."""
    rng = np.random.default_rng(100 + seed)
    R_a, R_b, R_e = (exp_so3(rng.normal(size=3)) for _ in range(3))
    base = exp_so3(rng.normal(size=3))
    edge_moment = base @ R_e @ np.array([12.0, -7.0, 0.0])  # in the range of the edge's Ktp
    contacts = [
        ContactModel(position=[0.1, -0.2, -0.8], orientation=R_a, Kfp=3e4, Kfd=400.0,
                     force=[5.0, -3.0, 200.0], name="point_a"),
        ContactModel(position=[-0.2, 0.3, -0.5], orientation=R_b, Kfp=[1e4, 2e4, 3e4],
                     Kfd=[100.0, 200.0, 300.0], force=[-20.0, 10.0, 150.0], name="point_b"),
        ContactModel(position=[0.3, 0.1, -0.3], orientation=R_e, Kfp=2e4, Kfd=300.0,
                     Ktp=[500.0, 800.0, 0.0], Ktd=[5.0, 8.0, 0.0], force=[0.0, 0.0, 300.0],
                     moment=edge_moment, name="edge"),
    ]  # fmt: skip
    model = ReducedModel(60.0, np.diag([8.0, 7.0, 3.0]), contacts, base_orientation=base)
    A, _ = model.linearize()
    assert_close(A, exp_map_jacobian(model, np.zeros(model.nu)))


def test_nonzero_input_does_not_change_A() -> None:
    """The contact rows are double integrators: A is the same Jacobian whatever the input."""
    model = random_model(7, 2)
    u = np.random.default_rng(0).normal(size=model.nu)
    A, _ = model.linearize()
    assert_close(A, exp_map_jacobian(model, u))
