"""The balance law that knows its limits: the LQR command projected onto admissible contact wrenches.

The thesis' first item of future work (friction cones, and here unilaterality and the CoP in the
contact surface) put into the law itself, as a small dense QP on the command, solved every tick:

    min_u  (u − u_lqr)ᵀ H (u − u_lqr)                                                 (C.1)
    s.t.   G_i ( w_i,now + L_i (Φ(τ_k) − I) x^Δ + L_i Γ(τ_k) u ) ≤ h_i   ∀ contact i, τ_k   (C.2)

- (G_i, h_i): the contact's admissible set, ``mechanics.wrench_cone`` rows in its own frame;
- w ≈ w* + L x^Δ: the surface-frame wrench of the reduced model (``constrained_wrench.py``, W.2),
  w_now its value now (the model's, w* + L x^Δ, unless a measured one is given);
- Φ, Γ: the linear model's response to u held over τ_k (``constrained_predict.py``, P.1);
- H = P + Γ_y(T)ᵀ X Γ_y(T) / T (``cost_hessian``), Γ_y the response of y = N x^Δ (SPEC §5) to a
  held input: the curvature of the LQR cost of holding a deviation δu = u − u_lqr over T — input
  cost plus the change of the Riccati value function V = yᵀXy at T — per unit of time (per step
  in the discrete form). Anchoring at u_lqr drops only the linear term, which is O(T²) because
  u_lqr minimises the HJB Hamiltonian (P u_lqr = −B_yᵀX y), and is exactly zero in the discrete
  form at T = dt, where H = P + B_dᵀXB_d is the Bellman Q-function's Hessian (eq. 5.13). So the
  effort a saturating contact loses moves to the inputs the value function finds cheapest — the
  other contacts' normal forces, the base — instead of simply vanishing from that contact.
- τ_k, T: tens of milliseconds (default 20, 50, 100 ms; T the last). A row a few ms ahead is
  barely controllable by an acceleration (Γ ≈ B τ on the damper, B τ²/2 on the spring); a row
  much beyond 0.1 s over-commits the held command (the loop is re-solved every tick anyway).

Why a projection and not a condensed MPC: its QP has nu variables whatever the horizon (12 for
two contacts, against N·nu for an MPC), everything but one matrix–vector product is built once
per linearisation, and a tick whose LQR command already satisfies (C.2) skips the QP and returns
u_lqr exactly. The rows are hard; when (C.2) is infeasible (a state already committed to leave the
set) the QP is solved again with a least-squares slack on every row, so the law always returns a
command, and the least violating one. (For the cone rows alone (C.2) is feasible at any state — a
held downward push raises every predicted f_z, and the cone widens with f_z — so that path is a
numerical safety net.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import daqp
import numpy as np
from numpy.typing import ArrayLike

from fsm_balance.compliance.constrained_predict import held_response, held_responses
from fsm_balance.compliance.constrained_wrench import sole_wrench_map
from fsm_balance.compliance.lqr import Form, LqrSolution
from fsm_balance.compliance.model import ReducedModel
from fsm_balance.compliance.so3 import Array
from fsm_balance.compliance.tradeoff import TradeOff
from fsm_balance.errors import ModelError
from fsm_balance.mechanics import wrench_cone

Status = Literal["inactive", "optimal", "softened", "failed"]
_NO_LOWER = -1e30  # DAQP's "no lower bound"
_INFEASIBLE = -1  # DAQP's exit flag for an infeasible problem


@dataclass(frozen=True)
class ContactLimits:
    """The admissible wrench set of one contact surface (``mechanics.wrench_cone``)."""

    friction: float | None = None  # Coulomb μ (inscribed pyramid); None: no friction rows
    half_extents: tuple[float, float] | None = None  # [m] CoP rectangle; None: no CoP rows
    min_force: float = 0.0  # [N] floor on the normal force
    yaw: bool = False  # torsional rows (need friction and half_extents)

    def cone(self) -> tuple[Array, Array]:
        """(G, h) with G w ≤ h on the surface-frame wrench w = (force, moment)."""
        return wrench_cone(friction=self.friction, half_extents=self.half_extents,
                           min_force=self.min_force, yaw=self.yaw)  # fmt: skip


@dataclass(frozen=True)
class ConstrainedConfig:
    """Horizon of the predicted wrenches and of the projection's cost."""

    horizon: tuple[float, ...] = (0.02, 0.05, 0.1)  # [s] points τ_k where (C.2) is imposed
    cost_horizon: float | None = None  # [s] T of H; None: the last horizon point
    softness: float = 1e-6  # when (C.2) is infeasible, slack s [N, N m] costs ‖s‖²/(2 softness)

    def __post_init__(self) -> None:
        if not self.horizon or any(not (np.isfinite(t) and t > 0.0) for t in self.horizon):
            raise ModelError(f"horizon must be positive times [s], got {self.horizon}")
        if self.cost_horizon is not None and not (np.isfinite(self.cost_horizon) and self.cost_horizon > 0.0):
            raise ModelError(f"cost_horizon must be a positive time [s], got {self.cost_horizon}")


@dataclass(frozen=True)
class Constraint:
    """Rows G u ≤ h on the command (mink's ``Constraint``)."""

    G: Array  # (m, nu)
    h: Array  # (m,)


@dataclass(frozen=True)
class ConstrainedCommand:
    """The projected command and how it was obtained."""

    u: Array  # (nu,) command
    status: Status  # inactive: u_lqr, no QP; softened: (C.2) infeasible; failed: solver error, u_lqr
    violation: float  # largest row violation of u [N or N m]; 0 when every row holds


@dataclass(frozen=True)
class _Rows:
    """(C.2) stacked over horizon points and contacts, split into its constant parts."""

    Gu: Array  # (m, nu): G L Γ(τ_k)
    Gx: Array  # (m, nx): G L (Φ(τ_k) − I)
    Gw: Array  # (m, 6n): G, the cone rows on w_now
    h: Array  # (m,)


def _cone_block(limits: Sequence[ContactLimits]) -> tuple[Array, Array]:
    """Block-diagonal cone rows (m₁, 6n) over the contacts, and their bounds."""
    cones = tuple(lim.cone() for lim in limits)
    G = np.zeros((sum(c[0].shape[0] for c in cones), 6 * len(cones)))
    r = 0
    for i, (Gi, _) in enumerate(cones):
        G[r : r + Gi.shape[0], 6 * i : 6 * i + 6] = Gi
        r += Gi.shape[0]
    return G, np.concatenate([c[1] for c in cones])


class ConstrainedLqr:
    """Eq. C.1–C.2 for one linearisation: built once, :meth:`command` every tick."""

    def __init__(
        self,
        model: ReducedModel,
        solution: LqrSolution,
        P: ArrayLike,
        limits: Sequence[ContactLimits],
        tradeoff: TradeOff | None = None,
        *,
        form: Form = "continuous",
        dt: float | None = None,
        config: ConstrainedConfig = ConstrainedConfig(),
    ) -> None:
        if len(limits) != model.n_contacts:
            raise ModelError(f"one ContactLimits per contact ({model.n_contacts}), got {len(limits)}")
        self.model = model
        self.config = config
        A, B = (tradeoff.A, tradeoff.B) if tradeoff is not None else model.linearize()
        A_y, B_y = (tradeoff.A_y, tradeoff.B_y) if tradeoff is not None else (A, B)
        self.w_ref, self.L = sole_wrench_map(model)
        Phi, Gam = held_responses(A, B, config.horizon)
        G, h = _cone_block(limits)
        eye = np.eye(model.nx)
        self.rows = _Rows(
            Gu=np.vstack([G @ self.L @ g for g in Gam]),
            Gx=np.vstack([G @ self.L @ (p - eye) for p in Phi]),
            Gw=np.vstack([G] * len(config.horizon)),
            h=np.tile(h, len(config.horizon)),
        )
        self._Phi, self._Gam = Phi, Gam
        T = config.cost_horizon or config.horizon[-1]
        self.H = cost_hessian(A_y, B_y, solution.X, P, T, form, dt)  # (nu, nu), eq. C.1

    def wrench_now(self, x: Array) -> Array:
        """The model's surface-frame wrenches now, w* + L x^Δ (6n,)."""
        return self.w_ref + self.L @ x

    def constraint(self, x: ArrayLike, wrench_now: ArrayLike | None = None) -> Constraint:
        """(C.2) as rows on u at state x^Δ; ``wrench_now`` (n,6) surface-frame, or the model's."""
        x = np.asarray(x, dtype=float)
        w = self.wrench_now(x) if wrench_now is None else np.asarray(wrench_now, dtype=float).reshape(-1)
        return Constraint(self.rows.Gu, self.rows.h - self.rows.Gw @ w - self.rows.Gx @ x)

    def command(self, x: ArrayLike, u_lqr: ArrayLike, wrench_now: ArrayLike | None = None) -> ConstrainedCommand:
        """The solution of C.1–C.2 at x^Δ: u_lqr itself when it already satisfies every row."""
        return project(self.H, self.constraint(x, wrench_now), u_lqr, self.config.softness)

    def predict(self, x: ArrayLike, u: ArrayLike, wrench_now: ArrayLike | None = None) -> Array:
        """Predicted surface-frame wrenches (k, n, 6) at the horizon points under u held."""
        x = np.asarray(x, dtype=float)
        w = self.wrench_now(x) if wrench_now is None else np.asarray(wrench_now, dtype=float).reshape(-1)
        dx = np.einsum("kij,j->ki", self._Phi, x) - x + np.einsum("kij,j->ki", self._Gam, np.asarray(u, float))
        return (w + dx @ self.L.T).reshape(len(self.config.horizon), self.model.n_contacts, 6)


def cost_hessian(A_y: Array, B_y: Array, X: Array, P: ArrayLike, T: float, form: Form = "continuous",
                 dt: float | None = None) -> Array:  # fmt: skip
    """H of eq. C.1: P + Γ_y(T)ᵀ X Γ_y(T) / T (continuous), or per step of the discrete LQR's own model.

    Continuous: Γ_y = ∫₀^T e^{A_y s} ds B_y (eq. P.1). Discrete (A_d = I + A_y dt, B_d = B_y dt,
    eq. 5.9–5.10): Γ_d = Σ_{j<k} A_dʲ B_d over k = round(T/dt) ≥ 1 steps, H = P + Γ_dᵀ X Γ_d / k, so
    T = dt gives the Bellman Q-function's Hessian P + B_dᵀ X B_d (eq. 5.13) exactly.
    """
    nu = B_y.shape[1]
    P = np.asarray(P, dtype=float)
    P = P * np.eye(nu) if P.ndim == 0 else np.diag(P) if P.ndim == 1 else P
    if form == "discrete":
        if dt is None or not dt > 0.0:
            raise ModelError(f"the discrete form needs a positive dt [s], got {dt}")
        steps = max(1, int(round(T / dt)))
        A_d, B_d = np.eye(A_y.shape[0]) + A_y * dt, B_y * dt
        Gam, term = np.zeros_like(B_d), B_d
        for _ in range(steps):
            Gam, term = Gam + term, A_d @ term
        H = P + Gam.T @ X @ Gam / steps
    else:
        Gam = held_response(A_y, B_y, T)[1]
        H = P + Gam.T @ X @ Gam / T
    return 0.5 * (H + H.T)


def project(H: Array, c: Constraint, u_lqr: ArrayLike, softness: float = 1e-6) -> ConstrainedCommand:
    """argmin (u − u_lqr)ᵀ H (u − u_lqr) s.t. c.G u ≤ c.h (eq. C.1), in δu = u − u_lqr.

    u_lqr is returned unchanged when it satisfies every row; an infeasible set is solved again
    with soft rows (:func:`_least_violation`).
    """
    u_lqr = np.asarray(u_lqr, dtype=float)
    slack = c.h - c.G @ u_lqr  # rows on δu: G δu ≤ slack
    if (slack >= 0.0).all():
        return ConstrainedCommand(u_lqr.copy(), "inactive", 0.0)
    m, n = slack.size, u_lqr.size
    lower = np.full(m, _NO_LOWER)
    du, _, exitflag, _ = daqp.solve(H, np.zeros(n), c.G, slack, lower, np.zeros(m, dtype=np.intc))
    status: Status = "optimal"
    if exitflag == _INFEASIBLE:
        du, exitflag = _least_violation(H, c.G, slack, softness)
        status = "softened"
    if exitflag != 1:
        return ConstrainedCommand(u_lqr.copy(), "failed", float(-slack.min()))
    u = u_lqr + du
    return ConstrainedCommand(u, status, max(0.0, float((c.G @ u - c.h).max())))


def _least_violation(H: Array, G: Array, b: Array, softness: float) -> tuple[Array, int]:
    """min ½ δᵀHδ + ‖s‖²/(2 softness) s.t. G δ − s ≤ b: the soft form of C.1 (always feasible)."""
    m, n = G.shape
    H_aug = np.zeros((n + m, n + m))
    H_aug[:n, :n] = H
    H_aug[n:, n:] = np.eye(m) / softness
    A_aug = np.hstack([G, -np.eye(m)])
    z, _, exitflag, _ = daqp.solve(H_aug, np.zeros(n + m), A_aug, b, np.full(m, _NO_LOWER), np.zeros(m, dtype=np.intc))
    return z[:n], exitflag
