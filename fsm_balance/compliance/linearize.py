"""Analytic linearisation of the reduced model at its static reference (SPEC §4, appendix A).

Derived anew rather than copied from appendix A (which has sign and index typos), with the
restoring sign of SPEC §2 and the error chart Θ of SPEC §3. Two terms the appendix drops are
kept, because a captured reference wrench is rarely an exact equilibrium:
``δ(J⁻¹) τ* = (J⁻¹ S(τ*) − S(J⁻¹ τ*)) δΘ`` (the net reference torque τ* seen through the
rotating inertia) and the lever-arm term ``S(f*) S(r)`` of the reference force.

Perturbations (R = exp(S δΘ) R*, R_cb = exp(S δΘ_i) R_cb*) give, with r = R* p_i and
C_i = theta_jacobian(R_c* R_rᵀ):
    δf_i = −Kfp (δcom − S(r) δΘ + R* δp_i) − Kfd (δċom − S(r) δω + R* δṗ_i)
    δt_i = −Ktp C_i (δΘ + R* δΘ_i) − Ktd (δω + R* δω_i)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from fsm_balance.compliance.so3 import Array, skew

if TYPE_CHECKING:
    from fsm_balance.compliance.contact import Contact
    from fsm_balance.compliance.model import ReducedModel

I3 = np.eye(3)


def _force_rows(c: Contact, R: Array) -> dict[str, Array]:
    """∂f_i/∂(com, Θ, ċom, ω, p_i, ṗ_i): the only columns the force depends on."""
    S_r = skew(c.lever)
    return {
        "com": -c.Kfp,
        "Omega": c.Kfp @ S_r,
        "comdot": -c.Kfd,
        "omega": c.Kfd @ S_r,
        "p": -c.Kfp @ R,
        "pdot": -c.Kfd @ R,
    }


def _moment_rows(c: Contact, R: Array) -> dict[str, Array]:
    """∂t_i/∂(Θ, ω, Θ_i, ω_i)."""
    KC = c.Ktp @ c.C
    return {"Omega": -KC, "omega": -c.Ktd, "Omega_c": -KC @ R, "w_c": -c.Ktd @ R}


_BASE = {"com": 0, "Omega": 3, "comdot": 6, "omega": 9}
_CONTACT = {"p": 0, "Omega_c": 3, "pdot": 6, "w_c": 9}


def _place(row: Array, o: int, blocks: dict[str, Array], scale: Array | float = 1.0) -> None:
    """Add ``scale @ block`` into row-block ``row`` at base columns or contact offset ``o``."""
    for key, block in blocks.items():
        col = _BASE[key] if key in _BASE else o + _CONTACT[key]
        row[:, col : col + 3] += scale @ block if isinstance(scale, np.ndarray) else scale * block


def linearize(model: ReducedModel) -> tuple[Array, Array]:
    """A (nx×nx) and B (nx×nu) of ẋ^Δ ≈ A x^Δ + B u^Δ, the Jacobian at x*, whatever f(x*)."""
    nx, nu, R = model.nx, model.nu, model.base_orientation
    A = np.zeros((nx, nx))
    B = np.zeros((nx, nu))
    A[0:3, 6:9] = I3
    A[3:6, 9:12] = I3
    J_inv = R @ model.inertia_inv @ R.T  # world inverse inertia at the reference
    tau = sum(np.cross(c.lever, c.force) + c.moment for c in model.contacts)  # net reference torque
    A[9:12, 3:6] += J_inv @ skew(tau) - skew(J_inv @ tau)
    for i, c in enumerate(model.contacts):
        o = 12 + 12 * i
        df = _force_rows(c, R)
        dt = _moment_rows(c, R)
        _place(A[6:9], o, df, 1.0 / model.mass)
        S_r = skew(c.lever)
        _place(A[9:12], o, df, J_inv @ S_r)  # lever arm times force perturbation
        _place(A[9:12], o, dt, J_inv)
        # δ(R p_i) × f* = −S(f*) (−S(r) δΘ + R* δp_i)
        S_f = skew(c.force)
        A[9:12, 3:6] += J_inv @ S_f @ S_r
        A[9:12, o : o + 3] += -J_inv @ S_f @ R
        A[o : o + 3, o + 6 : o + 9] = I3
        A[o + 3 : o + 6, o + 9 : o + 12] = I3
        B[o + 6 : o + 12, 6 * i : 6 * i + 6] = np.eye(6)
    return A, B


def force_jacobian(model: ReducedModel) -> Array:
    """M of z^Δ ≈ M x^Δ for z^Δ_i = Rᵀ K⁻¹ (w*_i − w_i), the scaled base-frame wrench error.

    At x* the model wrench equals the reference (rest pose construction), so the derivative of
    the rotation Rᵀ multiplies zero and M_i = −R*ᵀ K⁻¹ ∂w_i/∂x.
    """
    R = model.base_orientation
    M = np.zeros((model.nx, model.nx))
    for i, c in enumerate(model.contacts):
        o = 12 + 12 * i
        _place(M[o : o + 3], o, _force_rows(c, R), -R.T @ c.Kfp_inv)
        _place(M[o + 3 : o + 6], o, _moment_rows(c, R), -R.T @ c.Ktp_pinv)
    return M
