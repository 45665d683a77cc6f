"""Structure-preserving doubling (SDA) solvers for the algebraic Riccati equations of SPEC §6.

DARE  X = AᵀXA − AᵀXB(P + BᵀXB)⁻¹BᵀXA + Q   (G = B P⁻¹ Bᵀ, H = Q)
CARE  AᵀX + XA − X G X + Q = 0                 (mapped to a DARE-like pencil by a Cayley transform)

SDA (Chu, Fan, Lin 2005; Huang, Li, Lin 2018) iterates
    A ← A (I + G H)⁻¹ A,  G ← G + A (I + G H)⁻¹ G Aᵀ,  H ← H + Aᵀ H (I + G H)⁻¹ A
and H converges quadratically to the stabilising solution: ρ^(2^k) with ρ the closed-loop
spectral radius of the (Cayley-transformed) pencil, so 10–15 iterations reach round-off even
with dt = 2 ms, versus >10⁵ for the plain fixed-point iteration of eq. 5.11. Each step is one
n×n inverse and eight n×n products.
"""

from __future__ import annotations

import numpy as np

from fsm_balance.compliance.so3 import Array


class RiccatiNotConverged(RuntimeError):
    """The doubling iteration did not converge (the caller falls back to scipy)."""


def _sym(X: Array) -> Array:
    return 0.5 * (X + X.T)


def sda(A: Array, G: Array, H: Array, *, tol: float = 1e-14, max_iter: int = 60) -> tuple[Array, int]:
    """Run SDA from (A₀, G₀, H₀); returns (X = lim H_k, iterations).

    The increment Aᵀ H (I + GH)⁻¹ A shrinks like ‖A_k‖², doubly exponentially, so the stop
    test on it is reached well above round-off. Explicit inverses: at n ~ 50 an LAPACK getri
    plus a product is faster than getrs with 2n right-hand sides, and I + GH is well
    conditioned here (G, H ⪰ 0 make its eigenvalues ≥ 1).
    """
    eye = np.eye(A.shape[0])
    for k in range(1, max_iter + 1):
        T = np.linalg.inv(eye + G @ H)
        AT = A @ T
        dH = A.T @ (H @ (T @ A))
        G = G + AT @ G @ A.T
        H = H + dH
        A = AT @ A
        G = 0.5 * (G + G.T)
        H = 0.5 * (H + H.T)
        norm_h = np.linalg.norm(H)  # NaN anywhere in A, G or H reaches H within a step
        if not np.isfinite(norm_h):
            raise RiccatiNotConverged(f"non-finite iterate at step {k}")
        if np.linalg.norm(dH) <= tol * norm_h:
            return H, k
    raise RiccatiNotConverged(f"no convergence in {max_iter} doubling steps")


def dare_sda(A: Array, B: Array, Q: Array, P: Array, *, max_iter: int = 60) -> tuple[Array, int]:
    """Stabilising DARE solution by SDA."""
    G = _sym(B @ np.linalg.solve(P, B.T))
    return sda(A.copy(), G, _sym(Q), max_iter=max_iter)


def cayley_shift(A: Array, G: Array, Q: Array) -> float:
    """γ for the Cayley map λ ↦ (λ+γ)/(λ−γ): the geometric mean of the Hamiltonian's scales.

    Closed-loop poles far below or far above γ both map near the unit circle; a γ between
    the slow scale (Frobenius norms of Q and G give |λ|² ~ ‖Q‖‖G‖ for the LQR poles) and the
    open-loop scale ‖A‖ keeps every mapped pole well inside.
    """
    a = np.linalg.norm(A) / np.sqrt(A.shape[0])  # Frobenius / sqrt(n): an RMS eigenvalue scale
    lqr_scale = np.sqrt(np.sqrt(np.linalg.norm(Q) * np.linalg.norm(G)) / A.shape[0])
    return float(max(np.sqrt(max(a, 1e-12) * max(lqr_scale, 1e-12)), 1e-6))


def care_sda(
    A: Array, B: Array, Q: Array, P: Array, *, gamma: float | None = None, max_iter: int = 60
) -> tuple[Array, int]:
    """Stabilising CARE solution by Cayley transform + SDA.

    With A_m = A − γI, K = A_m + G A_m⁻ᵀ Q and Wm = Kᵀ: A₀ = I + 2γK⁻¹, G₀ = 2γ K⁻¹ G A_m⁻ᵀ,
    H₀ = 2γ Wm⁻¹ Q A_m⁻¹ (derived from (Ham + γI)[I; X] = (Ham − γI)[I; X] S).
    """
    n = A.shape[0]
    Q = _sym(Q)
    G = _sym(B @ np.linalg.solve(P, B.T))
    g = cayley_shift(A, G, Q) if gamma is None else float(gamma)
    eye = np.eye(n)
    Am_inv = np.linalg.inv(A - g * eye)
    K_inv = np.linalg.inv(A - g * eye + G @ Am_inv.T @ Q)
    A0 = eye + 2.0 * g * K_inv
    G0 = 2.0 * g * (K_inv @ G @ Am_inv.T)
    H0 = 2.0 * g * (K_inv.T @ Q @ Am_inv)
    return sda(A0, _sym(G0), _sym(H0), max_iter=max_iter)


def care_residual(A: Array, B: Array, Q: Array, P: Array, X: Array) -> float:
    """‖AᵀX + XA − XBP⁻¹BᵀX + Q‖ relative to the size of its terms."""
    XA = X @ A
    XB = X @ B
    quad = XB @ np.linalg.solve(P, XB.T)
    res = XA.T + XA - quad + Q
    scale = 2.0 * np.linalg.norm(XA) + np.linalg.norm(quad) + np.linalg.norm(Q)
    return float(np.linalg.norm(res) / max(scale, 1e-300))


def dare_residual(A: Array, B: Array, Q: Array, P: Array, X: Array) -> float:
    """‖AᵀXA − AᵀXB(P + BᵀXB)⁻¹BᵀXA + Q − X‖ relative to the size of its terms."""
    XA = X @ A
    BtXA = B.T @ XA
    quad = BtXA.T @ np.linalg.solve(P + B.T @ X @ B, BtXA)
    AtXA = A.T @ XA
    res = AtXA - quad + Q - X
    scale = np.linalg.norm(AtXA) + np.linalg.norm(quad) + np.linalg.norm(Q) + np.linalg.norm(X)
    return float(np.linalg.norm(res) / max(scale, 1e-300))
