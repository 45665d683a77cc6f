"""Contact wrenches in each contact's own frame, and their linear map at the reference (SPEC §2, §4).

The admissible set of a contact (``fsm_balance.mechanics.wrench_cone``) is written on the wrench
the environment exerts on the robot, in the surface frame, about the surface origin. The reduced
model's contact i is that surface: its frame is R_c = R R_cb (world <- contact) and its wrench
(f_i, t_i) of SPEC §2 acts at p_c, so the surface-frame wrench is

    w_i = (R_cᵀ f_i, R_cᵀ t_i).                                              (W.1)

Linearised at the reference with the perturbations of ``linearize.py`` (R = exp(S δΘ) R*,
R_cb = exp(S δΘ_i) R_cb*), the contact frame turns by η_i = δΘ + R* δΘ_i, so
R_cᵀ ≈ R_c*ᵀ (I − S(η_i)) and

    δ(R_cᵀ f_i) = R_c*ᵀ (δf_i + S(f*_i) η_i),   δ(R_cᵀ t_i) = R_c*ᵀ (δt_i + S(t*_i) η_i)   (W.2)

with δf_i, δt_i the world rows of ``linearize.py`` (appendix A). Hence w ≈ w* + L x^Δ, the
reference wrench w* = (R_c*ᵀ f*_i, R_c*ᵀ t*_i) being the offset.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from fsm_balance.compliance.linearize import _force_rows, _moment_rows, _place
from fsm_balance.compliance.so3 import Array, skew

if TYPE_CHECKING:
    from fsm_balance.compliance.model import ReducedModel


def sole_wrenches(model: ReducedModel, x: Array) -> Array:
    """Surface-frame wrenches (n,6) = (force [N], moment [N m]) on the robot at x^Δ (eq. W.1)."""
    s = model.state(x)
    forces, moments = model.wrenches_at(s)
    R_c = s.R @ s.R_cb  # (n,3,3) world <- contact
    return np.concatenate(
        [np.einsum("nji,nj->ni", R_c, forces), np.einsum("nji,nj->ni", R_c, moments)], axis=1
    )


def sole_wrench_map(model: ReducedModel) -> tuple[Array, Array]:
    """(w*, L): the reference surface-frame wrenches (6n,) and L (6n×nx) with w ≈ w* + L x^Δ (eq. W.2)."""
    R = model.base_orientation
    n = model.n_contacts
    L = np.zeros((6 * n, model.nx))
    w_ref = np.zeros(6 * n)
    for i, c in enumerate(model.contacts):
        o = 12 + 12 * i
        Rc_T = (R @ c.R_cb).T
        rows = np.zeros((6, model.nx))
        _place(rows[0:3], o, _force_rows(c, R))
        _place(rows[3:6], o, _moment_rows(c, R))
        eta = np.zeros((3, model.nx))  # η_i = δΘ + R* δΘ_i
        eta[:, 3:6] = np.eye(3)
        eta[:, o + 3 : o + 6] = R
        rows[0:3] += skew(c.force) @ eta
        rows[3:6] += skew(c.moment) @ eta
        L[6 * i : 6 * i + 3] = Rc_T @ rows[0:3]
        L[6 * i + 3 : 6 * i + 6] = Rc_T @ rows[3:6]
        w_ref[6 * i : 6 * i + 3] = Rc_T @ c.force
        w_ref[6 * i + 3 : 6 * i + 6] = Rc_T @ c.moment
    return w_ref, L
