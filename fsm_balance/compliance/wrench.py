"""Contact wrenches: an equilibrium reference distribution, and the force signal z^Δ of SPEC §5.

z^Δ_i is the error of the wrench the robot exerts ON THE ENVIRONMENT (minus the wrench on the
robot), rotated into the base frame and divided by the controller's stiffness:

    z^Δ_f,i = Rᵀ Kfp_i⁻¹ (f*_i − f_i),    z^Δ_t,i = Rᵀ Ktp_i⁺ (t*_i − t_i)

with (f_i, t_i) the measured wrench on the robot, (f*_i, t*_i) the reference wrench on the robot
and R the current base orientation. It is displacement-like [m, rad]: pushing a contact 1 cm
into a spring raises z by 1 cm, so M ≈ +I on the contact pose rows. A point contact's moment
(Ktp = 0) scales to zero (pseudo-inverse).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from fsm_balance.compliance.model import GRAVITY, ReducedModel
from fsm_balance.compliance.so3 import Array, skew
from fsm_balance.errors import ModelError


def equilibrium_wrenches(
    mass: float, lever_arms: ArrayLike, gravity: ArrayLike = GRAVITY, moment_weight: float = 1.0
) -> tuple[Array, Array]:
    """Minimum-norm contact forces and moments on the robot (world) that balance gravity.

    ``lever_arms`` (n,3) are the world vectors CoM → contact (R* p_i). Solves
    Σ f_i = −m g and Σ (r_i × f_i + t_i) = 0 for the least ‖(f, moment_weight · t)‖.
    Returns forces (n,3) [N] and moments (n,3) [N m].
    """
    r = np.atleast_2d(np.asarray(lever_arms, dtype=float))
    if r.ndim != 2 or r.shape[1] != 3 or not np.all(np.isfinite(r)):
        raise ModelError(f"lever_arms must be an (n,3) finite array, got shape {r.shape}")
    if moment_weight <= 0.0:
        raise ModelError(f"moment_weight must be positive, got {moment_weight}")
    n = r.shape[0]
    G = np.zeros((6, 6 * n))
    for i, ri in enumerate(r):
        G[0:3, 6 * i : 6 * i + 3] = np.eye(3)
        G[3:6, 6 * i : 6 * i + 3] = skew(ri)  # r × f
        G[3:6, 6 * i + 3 : 6 * i + 6] = np.eye(3) / moment_weight  # t = t_scaled / moment_weight
    target = np.concatenate([-mass * np.asarray(gravity, dtype=float), np.zeros(3)])
    w, *_ = np.linalg.lstsq(G, target, rcond=None)
    if np.linalg.norm(G @ w - target) > 1e-9 * max(1.0, float(np.linalg.norm(target))):
        raise ModelError("the contacts cannot balance gravity (degenerate lever arms)")
    w = w.reshape(n, 2, 3)
    return w[:, 0].copy(), w[:, 1] / moment_weight


def _check_wrenches(model: ReducedModel, forces: ArrayLike, moments: ArrayLike) -> tuple[Array, Array]:
    f = np.asarray(forces, dtype=float)
    t = np.asarray(moments, dtype=float)
    shape = (model.n_contacts, 3)
    if f.shape != shape or t.shape != shape:
        raise ModelError(f"measured forces and moments must have shape {shape}, got {f.shape} and {t.shape}")
    return f, t


def z_delta_from_wrenches_on_robot(
    model: ReducedModel, base_orientation: ArrayLike, forces: ArrayLike, moments: ArrayLike
) -> Array:
    """z^Δ (nx,) from measured wrenches ON THE ROBOT, world frame, (n,3) forces [N] and moments [N m]."""
    f, t = _check_wrenches(model, forces, moments)
    R = np.asarray(base_orientation, dtype=float)
    z = np.zeros(model.nx)
    for i, c in enumerate(model.contacts):
        o = 12 + 12 * i
        z[o : o + 3] = R.T @ (c.Kfp_inv @ (c.force - f[i]))
        z[o + 3 : o + 6] = R.T @ (c.Ktp_pinv @ (c.moment - t[i]))
    return z


def z_delta_from_wrenches_on_environment(
    model: ReducedModel, base_orientation: ArrayLike, forces: ArrayLike, moments: ArrayLike
) -> Array:
    """z^Δ (nx,) from measured wrenches the robot exerts ON THE ENVIRONMENT (a force sensor's sign)."""
    f, t = _check_wrenches(model, forces, moments)
    return z_delta_from_wrenches_on_robot(model, base_orientation, -f, -t)


def z_delta_of_state(model: ReducedModel, x: ArrayLike) -> Array:
    """The z^Δ the model itself predicts at x^Δ (its Jacobian at 0 is ``model.force_jacobian()``)."""
    forces, moments = model.wrenches(x)
    return z_delta_from_wrenches_on_robot(model, model.state(x).R, forces, moments)


def wrench_lists(wrenches: Sequence[tuple[ArrayLike, ArrayLike]]) -> tuple[Array, Array]:
    """Stack a list of per-contact (force, moment) pairs into (n,3) force and moment arrays."""
    return (
        np.array([np.asarray(f, dtype=float) for f, _ in wrenches]).reshape(-1, 3),
        np.array([np.asarray(t, dtype=float) for _, t in wrenches]).reshape(-1, 3),
    )
