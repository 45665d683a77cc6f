"""u = −K_y y^Δ around one captured reference (thesis eq. 2.26–2.28, SPEC §3–§6).

A :class:`Feedback` is fixed once captured: the reduced model linearised at the reference, the
force–kinematics trade-off (W, N) and the LQR gain. It evaluates

    x^Δ = (c − c*, Θ(R R*ᵀ), ċ, ω, per contact (p − p*, Θ(R_cb R*_cbᵀ), ṗ, ω_cb))   (SPEC §3)
    z^Δ = Rᵀ K⁻¹ (f* − f)  per contact                                                (SPEC §5)
    y^Δ = (I − W) x^Δ + W z^Δ                                                           (eq. 2.27)
    u   = −K_y y^Δ  (clipped to ± max_acceleration when set)                             (eq. 2.28)

then, with contact limits, u projected onto the commands whose predicted contact wrenches stay
admissible (eq. C.1–C.2, :mod:`~fsm_balance.balance.limits`), on a
:class:`~fsm_balance.balance.observation.BalanceObservation`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsm_balance.balance.limits import LimitsOutcome, project_command
from fsm_balance.balance.observation import BalanceObservation, theta
from fsm_balance.compliance import ReducedModel, TradeOff
from fsm_balance.compliance.constrained import ConstrainedLqr
from fsm_balance.compliance.wrench import z_delta_from_wrenches_on_robot


@dataclass(frozen=True)
class BalanceReference:
    """The state the law linearises around (captured from an observation)."""

    time: float  # [s]
    com: np.ndarray  # c* [m] world
    base_rotation: np.ndarray  # R*, world <- base
    kinematics: dict[str, tuple[np.ndarray, np.ndarray]]  # surface -> (p* [m], R*_cb), base axes
    surfaces: tuple[str, ...]  # the balanced contacts, in the order of the state vector


@dataclass(frozen=True)
class LawOutput:
    """One evaluation: the vectors of eq. 2.26–2.28 (nx each, u 6 per contact)."""

    x: np.ndarray
    z: np.ndarray
    y: np.ndarray
    u: np.ndarray
    limits: LimitsOutcome | None = None  # the projection of this tick (None: no limits, u = −K_y y^Δ)

    def per_contact(self, surfaces: tuple[str, ...]) -> dict[str, np.ndarray]:
        """u split per surface: (6,) CoM-frame (linear [m/s²], angular [rad/s²]), base axes."""
        return {s: self.u[6 * i:6 * i + 6] for i, s in enumerate(surfaces)}


@dataclass(frozen=True)
class Feedback:
    """The feedback law around one reference; see the module docstring."""

    model: ReducedModel
    trade: TradeOff
    K: np.ndarray  # (6 n, nx)
    reference: BalanceReference
    max_acceleration: float | None = None  # [m/s^2] clamp on every entry of u (before the projection)
    limits: ConstrainedLqr | None = None  # eq. C.1–C.2 around the same reference; None: the plain LQR

    def x_delta(self, obs: BalanceObservation) -> np.ndarray:
        ref = self.reference
        x = np.zeros(self.model.nx)
        x[0:3] = obs.com - ref.com
        x[3:6] = theta(obs.base_rotation @ ref.base_rotation.T)
        x[6:9] = obs.com_velocity
        x[9:12] = obs.base_angular_velocity
        for i, s in enumerate(ref.surfaces):
            c = obs.contact(s)
            p0, R0 = ref.kinematics[s]
            o = 12 + 12 * i
            x[o:o + 3] = c.position - p0
            x[o + 3:o + 6] = theta(c.rotation @ R0.T)
            x[o + 6:o + 9] = c.velocity
            x[o + 9:o + 12] = c.angular_velocity
        return x

    def z_delta(self, obs: BalanceObservation) -> np.ndarray:
        contacts = [obs.contact(s) for s in self.reference.surfaces]
        forces = np.array([c.force for c in contacts])
        moments = np.array([c.moment for c in contacts])
        return z_delta_from_wrenches_on_robot(self.model, obs.base_rotation, forces, moments)

    def evaluate(self, obs: BalanceObservation) -> LawOutput:
        x, z = self.x_delta(obs), self.z_delta(obs)
        y = self.trade.y(x, z)
        u = -self.K @ y
        if self.max_acceleration is not None:
            u = np.clip(u, -self.max_acceleration, self.max_acceleration)
        if self.limits is None:
            return LawOutput(x, z, y, u)
        projected = project_command(self.limits, obs, self.reference.surfaces, x, u)
        return LawOutput(x, z, y, projected.command.u, projected)

    def reference_wrenches(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """surface -> (force [N], moment [N.m]) of the reference, on the robot, world axes."""
        f, t = self.model.reference_wrenches()
        return {s: (f[i], t[i]) for i, s in enumerate(self.reference.surfaces)}
