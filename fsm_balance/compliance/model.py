"""The reduced model of SPEC §2: one rigid body on 6-axis spring-damper contacts.

``ReducedModel`` resolves every contact (``contact.py``) against the reference base orientation
and evaluates the nonlinear dynamics in the error coordinates of SPEC §3: positions and
velocities as differences, orientations through the Θ chart (``so3.py``). Nothing here knows
about robots.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from fsm_balance.compliance.contact import Contact, ContactModel, resolve_contact, resolve_gain, vec3
from fsm_balance.compliance.linearize import force_jacobian, linearize
from fsm_balance.compliance.so3 import (
    Array,
    cross,
    is_rotation,
    rotations_from_theta,
    theta_jacobian,
    theta_jacobians,
    thetas,
)
from fsm_balance.errors import ModelError

GRAVITY: Array = np.array([0.0, 0.0, -9.81])  # [m/s^2], world z up
__all__ = ["GRAVITY", "Contact", "ContactModel", "ReducedModel", "State"]


@dataclass(frozen=True)
class State:
    """The absolute state that an error vector x^Δ stands for (world unless said otherwise)."""

    com: Array
    R: Array  # world <- base
    comdot: Array
    omega: Array  # world
    p: Array  # (n,3) contact positions, CoM frame
    R_cb: Array  # (n,3,3) base <- contact
    pdot: Array  # (n,3) CoM frame
    w_cb: Array  # (n,3) base frame


class ReducedModel:
    """Single rigid body (mass, constant body inertia) on compliant contacts, around a static reference."""

    def __init__(
        self,
        mass: float,
        inertia: ArrayLike,
        contacts: Sequence[ContactModel],
        base_orientation: ArrayLike | None = None,
        com: ArrayLike = (0.0, 0.0, 0.0),
        gravity: ArrayLike = GRAVITY,
    ) -> None:
        if not np.isfinite(mass) or mass <= 0.0:
            raise ModelError(f"mass must be positive, got {mass} [kg]")
        inertia_arr = resolve_gain(inertia, np.eye(3), "inertia", definite=True)
        R = np.eye(3) if base_orientation is None else np.array(base_orientation, dtype=float)
        if not is_rotation(R):
            raise ModelError(f"base_orientation must be a rotation matrix, got {R.tolist()}")
        if len(contacts) == 0:
            raise ModelError("a reduced model needs at least one contact")
        self.mass = float(mass)  # [kg]
        self.inertia = inertia_arr  # body frame [kg m^2]
        self.inertia_inv = np.linalg.inv(inertia_arr)
        self.base_orientation = R
        self.com = vec3(com, "com")
        self.gravity = vec3(gravity, "gravity")
        self.contacts: tuple[Contact, ...] = tuple(
            resolve_contact(c, i, R, self.com) for i, c in enumerate(contacts)
        )
        self.n_contacts = len(self.contacts)
        self.nx = 12 + 12 * self.n_contacts
        self.nu = 6 * self.n_contacts
        self._stack()

    def _stack(self) -> None:
        """Per-contact constants stacked as (n,3) / (n,3,3) arrays for vectorised evaluation."""
        cs = self.contacts
        self._p0 = np.stack([c.p for c in cs])
        self._R_cb0 = np.stack([c.R_cb for c in cs])
        self._Kfp = np.stack([c.Kfp for c in cs])
        self._Kfd = np.stack([c.Kfd for c in cs])
        self._Ktp = np.stack([c.Ktp for c in cs])
        self._Ktd = np.stack([c.Ktd for c in cs])
        self._p_r = np.stack([c.rest_position for c in cs])
        self._R_r = np.stack([c.rest_orientation for c in cs])

    def state(self, x: ArrayLike) -> State:
        """The absolute state of the error vector x^Δ (orientations through the Θ chart)."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.nx,):
            raise ModelError(f"state must have shape ({self.nx},), got {x.shape}")
        blocks = x[12:].reshape(self.n_contacts, 4, 3)
        rots = rotations_from_theta(np.vstack([x[3:6], blocks[:, 1]]))
        return State(
            com=self.com + x[0:3],
            R=rots[0] @ self.base_orientation,
            comdot=x[6:9],
            omega=x[9:12],
            p=self._p0 + blocks[:, 0],
            R_cb=rots[1:] @ self._R_cb0,
            pdot=blocks[:, 2],
            w_cb=blocks[:, 3],
        )

    def wrenches(self, x: ArrayLike) -> tuple[Array, Array]:
        """Forces (n,3) [N] and moments (n,3) [N m] on the robot, world frame, at state x^Δ."""
        return self.wrenches_at(self.state(x))

    def wrenches_at(self, s: State) -> tuple[Array, Array]:
        """:meth:`wrenches` of an already unpacked state."""
        arms = s.p @ s.R.T  # (n,3) world lever arms R p_i
        p_c = s.com + arms
        pdot_c = s.comdot + cross(s.omega, arms) + s.pdot @ s.R.T
        w_c = s.omega + s.w_cb @ s.R.T
        R_c = s.R @ s.R_cb  # (n,3,3)
        rot_err = thetas(R_c @ self._R_r.transpose(0, 2, 1))
        forces = -np.einsum("nij,nj->ni", self._Kfp, p_c - self._p_r) - np.einsum("nij,nj->ni", self._Kfd, pdot_c)
        moments = -np.einsum("nij,nj->ni", self._Ktp, rot_err) - np.einsum("nij,nj->ni", self._Ktd, w_c)
        return forces, moments

    def rates(self, s: State, forces: Array, moments: Array, u: ArrayLike) -> Array:
        """ẋ^Δ from an unpacked state, its wrenches (:meth:`wrenches_at`) and the input u."""
        u = np.asarray(u, dtype=float)
        if u.shape != (self.nu,):
            raise ModelError(f"input must have shape ({self.nu},), got {u.shape}")
        arms = s.p @ s.R.T
        torque = cross(arms, forces).sum(axis=0) + moments.sum(axis=0)
        J = s.R @ self.inertia @ s.R.T
        J_inv = s.R @ self.inertia_inv @ s.R.T
        xdot = np.empty(self.nx)
        xdot[0:3] = s.comdot
        xdot[3:6] = theta_jacobian(s.R @ self.base_orientation.T) @ s.omega
        xdot[6:9] = forces.sum(axis=0) / self.mass + self.gravity
        xdot[9:12] = J_inv @ (torque - cross(s.omega, J @ s.omega))
        blocks = xdot[12:].reshape(self.n_contacts, 4, 3)
        C = theta_jacobians(s.R_cb @ self._R_cb0.transpose(0, 2, 1))
        blocks[:, 0] = s.pdot
        blocks[:, 1] = np.einsum("nij,nj->ni", C, s.w_cb)
        blocks[:, 2:4] = u.reshape(self.n_contacts, 2, 3)
        return xdot

    def dynamics(self, x: ArrayLike, u: ArrayLike) -> Array:
        """The nonlinear model of SPEC §2 in the error coordinates of SPEC §3: ẋ^Δ."""
        s = self.state(x)
        return self.rates(s, *self.wrenches_at(s), u)

    def linearize(self) -> tuple[Array, Array]:
        """Analytic A, B of ẋ^Δ ≈ A x^Δ + B u^Δ at the reference (see ``linearize.py``)."""
        return linearize(self)

    def force_jacobian(self) -> Array:
        """M with z^Δ ≈ M x^Δ (eq. 2.35), z as in SPEC §5."""
        return force_jacobian(self)

    def reference_wrenches(self) -> tuple[Array, Array]:
        """Reference forces and moments on the robot, world frame, (n,3) each."""
        return np.stack([c.force for c in self.contacts]), np.stack([c.moment for c in self.contacts])

