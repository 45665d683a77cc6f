"""One compliant contact: as configured (``ContactModel``) and resolved at the reference (``Contact``).

Gains are given as a scalar (isotropic), a 3-vector (diagonal in the contact frame at the
reference, K = R_c* diag(k) R_c*ᵀ) or a world 3×3, and resolved to world 3×3 matrices. The rest
pose follows from the reference wrench on the robot (SPEC §2): p_r = p_c* + Kfp⁻¹ f* and
−Ktp Θ(R_c* R_rᵀ) = t*, solved with the pseudo-inverse so that point (Ktp = 0) and edge
(semidefinite Ktp) contacts work, provided t* lies in the range of Ktp.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from fsm_balance.compliance.so3 import Array, is_rotation, rotation_from_theta, theta_jacobian
from fsm_balance.errors import ModelError

GainSpec = float | ArrayLike  # scalar, 3-vector (contact frame at the reference) or 3x3 (world)
_SYM_TOL = 1e-9  # relative tolerance for symmetry / semidefiniteness checks


def vec3(value: ArrayLike, what: str) -> Array:
    """A finite float 3-vector, or a ModelError naming ``what``."""
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ModelError(f"{what} must be a finite 3-vector, got {np.asarray(value).tolist()}")
    return arr


@dataclass(frozen=True)
class ContactModel:
    """One compliant contact as configured: pose in the CoM frame, gains, reference wrench."""

    position: Array  # (3,) contact position in the CoM frame at the reference [m]
    orientation: Array  # (3,3) R_cb, base <- contact
    Kfp: GainSpec  # linear stiffness [N/m]
    Kfd: GainSpec = 0.0  # linear damping [N s/m]
    Ktp: GainSpec = 0.0  # angular stiffness [N m/rad]; 0 for a point contact
    Ktd: GainSpec = 0.0  # angular damping [N m s/rad]
    force: Array = field(default_factory=lambda: np.zeros(3))  # reference force on the robot, world [N]
    moment: Array = field(default_factory=lambda: np.zeros(3))  # reference moment on the robot, world [N m]
    name: str = ""

    def __post_init__(self) -> None:
        label = self.name or "contact"
        object.__setattr__(self, "position", vec3(self.position, f"{label}: position"))
        object.__setattr__(self, "force", vec3(self.force, f"{label}: force"))
        object.__setattr__(self, "moment", vec3(self.moment, f"{label}: moment"))
        R = np.array(self.orientation, dtype=float)
        if not is_rotation(R):
            raise ModelError(f"{label}: orientation must be a rotation matrix, got {R.tolist()}")
        object.__setattr__(self, "orientation", R)


@dataclass(frozen=True)
class Contact:
    """A contact resolved at the reference: world 3×3 gains, lever arm, rest pose."""

    name: str
    p: Array  # reference position in the CoM frame [m]
    R_cb: Array  # reference orientation, base <- contact
    lever: Array  # R* p, world lever arm from the CoM [m]
    Kfp: Array  # world 3x3 [N/m]
    Kfd: Array  # world 3x3 [N s/m]
    Ktp: Array  # world 3x3 [N m/rad]
    Ktd: Array  # world 3x3 [N m s/rad]
    Kfp_inv: Array
    Ktp_pinv: Array  # pseudo-inverse: Ktp may be semidefinite (edge) or zero (point)
    force: Array  # reference force on the robot, world [N]
    moment: Array  # reference moment on the robot, world [N m]
    rest_position: Array  # p_r, world [m]
    rest_orientation: Array  # R_r, world <- rest
    C: Array  # theta_jacobian(R_c* R_rᵀ): linear map of orientation perturbations into Θ


def resolve_gain(spec: GainSpec, Rc: Array, what: str, *, definite: bool = False) -> Array:
    """A gain as a world 3×3: scalar k → kI, 3-vector → R_c diag(k) R_cᵀ, 3×3 → as given (checked)."""
    K = np.array(spec, dtype=float)
    if K.ndim == 0:
        K = float(K) * np.eye(3)
    elif K.shape == (3,):
        K = Rc @ np.diag(K) @ Rc.T
    elif K.shape != (3, 3):
        raise ModelError(f"{what} must be a scalar, a 3-vector or a 3x3 matrix, got shape {K.shape}")
    if not np.all(np.isfinite(K)):
        raise ModelError(f"{what} has non-finite entries: {K.tolist()}")
    scale = max(1.0, float(np.abs(K).max()))
    if np.abs(K - K.T).max() > _SYM_TOL * scale:
        raise ModelError(f"{what} must be symmetric, got {K.tolist()}")
    K = 0.5 * (K + K.T)
    eig_min = float(np.linalg.eigvalsh(K).min())
    if definite and eig_min <= _SYM_TOL * scale:
        raise ModelError(f"{what} must be positive definite (smallest eigenvalue {eig_min:.6g})")
    if eig_min < -_SYM_TOL * scale:
        raise ModelError(f"{what} must be positive semidefinite (smallest eigenvalue {eig_min:.6g})")
    return K


def rest_orientation(Rc: Array, Ktp: Array, Ktp_pinv: Array, moment: Array, label: str) -> Array:
    """R_r with −Ktp Θ(R_c* R_rᵀ) = t*, the minimum-norm angular deflection (rotation < 90°)."""
    th = -Ktp_pinv @ moment
    residual = moment + Ktp @ th
    if np.linalg.norm(residual) > 1e-8 * max(1.0, float(np.linalg.norm(moment))):
        raise ModelError(
            f"{label}: reference moment {moment.tolist()} [N m] has a component {residual.tolist()} "
            "along axes where Ktp is zero; a point or edge contact cannot exert it"
        )
    if th @ th > 1.0:
        raise ModelError(
            f"{label}: reference moment {moment.tolist()} [N m] needs an angular deflection beyond "
            f"90 degrees (|Ktp^-1 t*| = {np.linalg.norm(th):.4g} > 1): Ktp too small"
        )
    return rotation_from_theta(th).T @ Rc


def resolve_contact(c: ContactModel, index: int, R: Array, com: Array) -> Contact:
    """Resolve ``c`` against the base orientation R* and CoM com* of the reference."""
    label = f"contact {index} '{c.name}'" if c.name else f"contact {index}"
    Rc = R @ c.orientation
    Kfp = resolve_gain(c.Kfp, Rc, f"{label}: Kfp", definite=True)
    Ktp = resolve_gain(c.Ktp, Rc, f"{label}: Ktp")
    Ktp_pinv = np.linalg.pinv(Ktp, rcond=1e-10, hermitian=True)
    Kfp_inv = np.linalg.inv(Kfp)
    R_r = rest_orientation(Rc, Ktp, Ktp_pinv, c.moment, label)
    return Contact(
        name=c.name or f"contact_{index}",
        p=c.position,
        R_cb=c.orientation,
        lever=R @ c.position,
        Kfp=Kfp,
        Kfd=resolve_gain(c.Kfd, Rc, f"{label}: Kfd"),
        Ktp=Ktp,
        Ktd=resolve_gain(c.Ktd, Rc, f"{label}: Ktd"),
        Kfp_inv=Kfp_inv,
        Ktp_pinv=Ktp_pinv,
        force=c.force,
        moment=c.moment,
        rest_position=com + R @ c.position + Kfp_inv @ c.force,
        rest_orientation=R_r,
        C=theta_jacobian(Rc @ R_r.T),
    )
