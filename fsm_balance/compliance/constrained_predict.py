"""The linear model's response over a short horizon to a held command (zero-order hold).

With ẋ^Δ = A x^Δ + B u held constant over [0, τ]:

    x^Δ(τ) = Φ(τ) x^Δ + Γ(τ) u,   Φ(τ) = e^{Aτ},   Γ(τ) = ∫₀^τ e^{As} ds B,        (P.1)

both read off one matrix exponential, exp([[A, B], [0, 0]] τ) = [[Φ, Γ], [0, I]] (Van Loan
1978). Computed once per linearisation (one n×n exponential per horizon point, ~1 ms at
nx = 36), never per tick.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.linalg as sla

from fsm_balance.compliance.so3 import Array
from fsm_balance.errors import ModelError


def held_response(A: Array, B: Array, tau: float) -> tuple[Array, Array]:
    """(Φ(τ), Γ(τ)) of eq. P.1 for a command held over τ [s]."""
    if not np.isfinite(tau) or tau <= 0.0:
        raise ModelError(f"a horizon point must be a positive time [s], got {tau}")
    nx, nu = B.shape
    aug = np.zeros((nx + nu, nx + nu))
    aug[:nx, :nx] = A
    aug[:nx, nx:] = B
    E = sla.expm(aug * tau)
    return E[:nx, :nx], E[:nx, nx:]


def held_responses(A: Array, B: Array, taus: Sequence[float]) -> tuple[Array, Array]:
    """Φ (k,nx,nx) and Γ (k,nx,nu) at each horizon point (eq. P.1)."""
    pairs = [held_response(A, B, t) for t in taus]
    return np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])
