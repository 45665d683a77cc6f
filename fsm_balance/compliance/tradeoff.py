"""The force–kinematics trade-off of SPEC §5 (eq. 2.31–2.37, 3.3).

y^Δ = (I − W) x^Δ + W z^Δ mixes each contact's pose error with its scaled wrench error. With
z^Δ ≈ M x^Δ, y^Δ ≈ N x^Δ, N = I − W + W M, and the LQR is designed on A_y = N A N⁻¹,
B_y = N B, Q_y = N⁻ᵀ Q N⁻¹. In the nominal model this is only a change of coordinates
(K_y N = K); what it buys is that, under modelling error, the MEASURED wrench enters the loop.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from fsm_balance.compliance.model import ReducedModel
from fsm_balance.compliance.so3 import Array
from fsm_balance.errors import ModelError

AXES = "xyz"
MIN_SINGULAR = 1e-6  # smallest singular value allowed in a 3x3 block of N (N is near identity)


class TradeOffError(ModelError):
    """N = I − W + W M is singular or badly conditioned at a contact's force or moment block."""

    def __init__(self, message: str, *, contact: str, kind: str, axis: str) -> None:
        self.contact = contact
        self.kind = kind  # "force" or "moment"
        self.axis = axis  # "x", "y" or "z", base frame
        super().__init__(message)


def _weights(values: Sequence[ArrayLike] | float | None, model: ReducedModel, kind: str) -> Array:
    """Per-contact weights (n,3) in [0, 1); a scalar (per contact, or for all) applies to every axis."""
    n = model.n_contacts
    if values is None:
        return np.zeros((n, 3))
    if isinstance(values, int | float | np.floating | np.integer):
        values = [values] * n  # type: ignore[list-item]
    if len(values) != n:
        raise ModelError(f"w_{kind} needs one entry per contact ({n}), got {len(values)}")
    out = np.zeros((n, 3))
    for i, v in enumerate(values):
        name = model.contacts[i].name
        arr = np.broadcast_to(np.asarray(v, dtype=float), (3,)) if np.ndim(v) == 0 else np.asarray(v, dtype=float)
        if arr.shape != (3,):
            raise ModelError(f"w_{kind} of contact '{name}' must be a scalar or a 3-vector, got {np.shape(v)}")
        for a, w in enumerate(arr):
            if not (0.0 <= w < 1.0):  # also rejects NaN
                raise ModelError(
                    f"w_{kind} of contact '{name}', axis {AXES[a]} is {w}: weights must lie in [0, 1) "
                    "(1 would drop the pose information of that axis)"
                )
        out[i] = arr
    return out


class TradeOff:
    """W, M, N and the transformed design matrices for one model and one choice of weights."""

    def __init__(
        self,
        model: ReducedModel,
        w_force: Sequence[ArrayLike] | float | None = None,
        w_moment: Sequence[ArrayLike] | float | None = None,
        *,
        min_singular: float = MIN_SINGULAR,
    ) -> None:
        self.model = model
        self.w_force = _weights(w_force, model, "force")
        self.w_moment = _weights(w_moment, model, "moment")
        diag = np.zeros(model.nx)
        for i in range(model.n_contacts):
            o = 12 + 12 * i
            diag[o : o + 3] = self.w_force[i]
            diag[o + 3 : o + 6] = self.w_moment[i]
        self.W = np.diag(diag)
        self.A, self.B = model.linearize()
        self.M = model.force_jacobian()
        self.is_identity = not diag.any()
        if self.is_identity:  # W = 0: exactly the plain state feedback, no round-off
            self.N = np.eye(model.nx)
            self.N_inv = np.eye(model.nx)
            self.A_y, self.B_y = self.A.copy(), self.B.copy()
        else:
            self.N = np.eye(model.nx) - self.W + self.W @ self.M
            self._check(min_singular)
            self.N_inv = np.linalg.inv(self.N)
            self.A_y = self.N @ self.A @ self.N_inv
            self.B_y = self.N @ self.B

    def _check(self, min_singular: float) -> None:
        """N is block lower-triangular with identity blocks except each contact's 3x3 pose blocks."""
        for i, c in enumerate(self.model.contacts):
            for k, kind in enumerate(("force", "moment")):
                r = 12 + 12 * i + 3 * k
                _, s, vt = np.linalg.svd(self.N[r : r + 3, r : r + 3])
                if not np.all(np.isfinite(s)) or s[-1] < min_singular * max(1.0, s[0]):
                    axis = AXES[int(np.argmax(np.abs(vt[-1])))] if np.all(np.isfinite(vt)) else "?"
                    raise TradeOffError(
                        f"contact '{c.name}': N = I - W + W M is singular or badly conditioned on its "
                        f"{kind} block, axis {axis} (smallest singular value {s[-1]:.3g}); lower "
                        f"w_{kind} there (now {getattr(self, 'w_' + kind)[i].tolist()})",
                        contact=c.name,
                        kind=kind,
                        axis=axis,
                    )

    def Q_y(self, Q: ArrayLike) -> Array:
        """N⁻ᵀ Q N⁻¹ (eq. 3.3), so that tuning Q keeps meaning the pose errors."""
        Q = np.asarray(Q, dtype=float)
        if Q.shape != (self.model.nx, self.model.nx):
            raise ModelError(f"Q must be {self.model.nx}x{self.model.nx}, got {Q.shape}")
        if self.is_identity:
            return Q.copy()
        Qy = self.N_inv.T @ Q @ self.N_inv
        return 0.5 * (Qy + Qy.T)

    def y(self, x_delta: ArrayLike, z_delta: ArrayLike) -> Array:
        """y^Δ = (I − W) x^Δ + W z^Δ (W diagonal: elementwise, exact for W = 0)."""
        if self.is_identity:
            return np.array(x_delta, dtype=float)
        w = np.diag(self.W)
        return (1.0 - w) * np.asarray(x_delta, dtype=float) + w * np.asarray(z_delta, dtype=float)
