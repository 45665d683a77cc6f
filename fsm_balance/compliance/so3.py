"""SO(3) helpers: skew matrices, the axis-sine Θ (SPEC §1) and the Θ chart used as error coordinates.

The orientation error of SPEC §3 is ``Θ(R R*ᵀ) = sin(φ) a`` for a relative rotation of angle φ
about the unit axis a. It is a chart of SO(3) on angles below 90°; ``rotation_from_theta`` is its
inverse on that branch, so the nonlinear model can be written in the error coordinates themselves.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fsm_balance.errors import ModelError

Array = NDArray[np.float64]


def skew(w: ArrayLike) -> Array:
    """S(w): the matrix with S(w) v = w × v."""
    x, y, z = np.asarray(w, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def cross(a: Array, b: Array) -> Array:
    """a × b over the last axis (broadcasting); np.cross is ~10x slower on small arrays."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def theta(R: ArrayLike) -> Array:
    """Θ(R) = 0.5 vec(R − Rᵀ), the axis-sine of R (eq. 2.18)."""
    R = np.asarray(R, dtype=float)
    return 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def exp_so3(phi: ArrayLike) -> Array:
    """The exponential map: rotation of angle |phi| about phi / |phi| (Rodrigues)."""
    phi = np.asarray(phi, dtype=float)
    angle2 = float(phi @ phi)
    S = skew(phi)
    if angle2 < 1e-12:  # Taylor series, exact to double precision at these angles
        a = 1.0 - angle2 / 6.0
        b = 0.5 - angle2 / 24.0
    else:
        angle = np.sqrt(angle2)
        a = np.sin(angle) / angle
        b = (1.0 - np.cos(angle)) / angle2
    return np.eye(3) + a * S + b * (S @ S)


def rotation_from_theta(th: ArrayLike) -> Array:
    """The rotation E of angle ≤ 90° with Θ(E) = th (inverse of the error chart); needs |th| ≤ 1."""
    th = np.asarray(th, dtype=float)
    s = float(np.sqrt(th @ th))
    if s > 1.0:
        raise ModelError(
            f"axis-sine orientation error {th.tolist()} has norm {s:.6g} > 1: the Θ chart only "
            "covers relative rotations below 90 degrees"
        )
    scale = 1.0 + s * s / 6.0 if s < 1e-6 else np.arcsin(s) / s  # arcsin(s)/s
    return exp_so3(scale * th)


def theta_jacobian(E: ArrayLike) -> Array:
    """d Θ(exp(S(η)) E) / dη at η = 0, i.e. 0.5 (tr(E) I − E); also the rate map Θ̇ = C ω."""
    E = np.asarray(E, dtype=float)
    return 0.5 * (np.trace(E) * np.eye(3) - E)


def rotations_from_theta(th: ArrayLike) -> Array:
    """Vectorised :func:`rotation_from_theta` over the rows of a (k,3) array; returns (k,3,3)."""
    th = np.asarray(th, dtype=float).reshape(-1, 3)
    s2 = np.einsum("ij,ij->i", th, th)
    if (s2 > 1.0).any():
        return np.stack([rotation_from_theta(t) for t in th])  # raises with the offending vector
    s = np.sqrt(s2)
    small = s < 1e-6
    safe = np.where(small, 1.0, s)
    scale = np.where(small, 1.0 + s2 / 6.0, np.arcsin(np.minimum(s, 1.0)) / safe)
    phi = th * scale[:, None]
    a2 = s2 * scale**2  # squared rotation angle
    tiny = a2 < 1e-12
    a = np.sqrt(np.where(tiny, 1.0, a2))
    sa = np.where(tiny, 1.0 - a2 / 6.0, np.sin(a) / a)
    cb = np.where(tiny, 0.5 - a2 / 24.0, (1.0 - np.cos(a)) / np.where(tiny, 1.0, a2))
    S = np.zeros((th.shape[0], 3, 3))
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -phi[:, 2], phi[:, 1], -phi[:, 0]
    S[:, 1, 0], S[:, 2, 0], S[:, 2, 1] = phi[:, 2], -phi[:, 1], phi[:, 0]
    return np.eye(3) + sa[:, None, None] * S + cb[:, None, None] * (S @ S)


def thetas(R: ArrayLike) -> Array:
    """Vectorised :func:`theta` over a (k,3,3) stack; returns (k,3)."""
    R = np.asarray(R, dtype=float)
    return 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)


def theta_jacobians(E: ArrayLike) -> Array:
    """Vectorised :func:`theta_jacobian` over a (k,3,3) stack."""
    E = np.asarray(E, dtype=float)
    tr = np.trace(E, axis1=1, axis2=2)
    return 0.5 * (tr[:, None, None] * np.eye(3) - E)


def is_rotation(R: ArrayLike, tol: float = 1e-9) -> bool:
    """True when R is a 3×3 orthonormal matrix with determinant +1 (within tol)."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        return False
    return bool(np.allclose(R.T @ R, np.eye(3), atol=tol) and abs(np.linalg.det(R) - 1.0) < tol)


def rot_x(angle: float) -> Array:
    """Rotation of ``angle`` [rad] about the x axis."""
    return exp_so3([angle, 0.0, 0.0])
