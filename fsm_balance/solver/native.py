"""The native backend: the thesis' whole-body QP (eq. 3.4–3.20) on pinocchio, solved by qpsolvers.

Decision variable x = [q̈] (position mode) or [q̈, f_1 … f_nc] (torque mode, f_i the surface-frame
wrench of contact i). The problem (``build_qp``, pure):

- objective: Σ_tasks w Jᵀ diag(dimWeight) J (weighted least squares of the acceleration tasks)
  + ``regularization`` ‖q̈‖²; torque mode adds ``force_regularization`` ‖f‖² and
  ``torque_cost`` ‖τ‖²;
- equalities: the contacts' kinematic rows (``Contact.kinematic_rows``); torque mode adds the
  floating-base (under-actuation) rows M_B q̈ + h_B = Σ J_c,Bᵀ f (eq. 3.15–3.16);
- bounds: the base ±``base_bound`` (eq. 3.9–3.10) and the joints' velocity damper (eq.
  3.11–3.14, below);
- inequalities (torque mode): τ_min ≤ M_j q̈ + h_j − Σ J_c,jᵀ f ≤ τ_max (eq. 3.17–3.20), the
  friction pyramids and the CoP rectangles (``Contact.wrench_inequalities``).

Velocity damper, with d_lo = q − q_min, d_up = q_max − q, q_i = interaction·range,
q_s = safety·range (eq. 3.13–3.14)::

    lb dt = max(q̇_min, −ζ (d_lo − q_s)/(q_i − q_s)) − q̇      (eq. 3.11, the damper term's sign
    ub dt = min(q̇_max,  ζ (d_up − q_s)/(q_i − q_s)) − q̇       restored: it bounds the velocity
                                                               towards the limit)

so the velocity towards a limit shrinks linearly to zero at the safety distance.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import qpsolvers
from numpy.typing import NDArray

from fsm_balance.control.timing import SOLVER_CALL
from fsm_balance.errors import SolverError
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.qp import LinearConstraint, QPProblem, Settings
from fsm_balance.solver.task import Task

Array = NDArray[np.float64]

_SOLVER_NAMES = {"daqp": "daqp", "quadprog": "quadprog", "proxqp": "proxqp", "osqp": "osqp"}
_SOLVER_OPTIONS: dict[str, dict[str, Any]] = {
    "daqp": {},
    "quadprog": {},
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0, "backend": "dense"},
    "osqp": {"eps_abs": 1e-6, "eps_rel": 1e-6, "polishing": True, "max_iter": 20000, "verbose": False},
}


class NativeBackend:
    """pinocchio + qpsolvers implementation of the QP (see the module docstring)."""

    def __init__(self, model: RobotModel, config: Settings, dt: float) -> None:
        self.model = model
        self.config = config
        self.dt = dt
        self.torque_mode = config.control_mode == "torque"
        if config.qp_solver not in qpsolvers.available_solvers:
            raise SolverError(
                f"qp_solver '{config.qp_solver}' is not installed (available: {', '.join(qpsolvers.available_solvers)})"
            )
        nj = model.n_joints
        lo, hi = model.lower_position_limit, model.upper_position_limit
        rng = hi - lo
        self._limited = np.isfinite(rng) & (rng > 0.0)
        rng = np.where(self._limited, rng, 1.0)
        self._q_i = config.interval * rng
        self._q_s = config.security * rng
        vel = config.velocity_scale * model.velocity_limit  # [rad/s]
        self._v_max = np.where(np.isfinite(vel), vel, config.base_bound)
        self._tau_max = model.effort_limit
        self._jq = slice(7, 7 + nj)
        self._jv = slice(6, 6 + nj)

    # ---- backend protocol ----------------------------------------------------------------
    def on_add_task(self, task: Task) -> None:
        """Native tasks need no registration."""

    def on_remove_task(self, task: Task) -> None:
        """Native tasks need no registration."""

    def on_add_contact(self, contact: Contact) -> None:
        """Native contacts need no registration."""

    def on_remove_contact(self, contact: Contact) -> None:
        """Native contacts need no registration."""

    # ---- the problem ---------------------------------------------------------------------
    def joint_acceleration_bounds(self) -> tuple[Array, Array]:
        """(lb, ub) on the joints' q̈ from the velocity damper (eq. 3.11–3.14) [rad/s^2]."""
        m, cfg, dt = self.model, self.config, self.dt
        bound = cfg.base_bound
        if not cfg.joint_limits:
            return np.full(m.n_joints, -bound), np.full(m.n_joints, bound)
        q, qd = m.q[self._jq], m.v[self._jv]
        scale = cfg.damper / (self._q_i - self._q_s)  # ζ / (q_i − q_s)
        damp_lo = -scale * ((q - m.lower_position_limit) - self._q_s)
        damp_hi = scale * ((m.upper_position_limit - q) - self._q_s)
        v_lo = np.where(self._limited, np.maximum(-self._v_max, damp_lo), -self._v_max)  # [rad/s]
        v_hi = np.where(self._limited, np.minimum(self._v_max, damp_hi), self._v_max)
        v_hi = np.maximum(v_hi, v_lo)  # beyond both safety margins (tiny ranges): keep the set non-empty
        return np.clip((v_lo - qd) / dt, -bound, bound), np.clip((v_hi - qd) / dt, -bound, bound)

    def layout(self, contacts: list[Contact]) -> dict[str, slice]:
        nv = self.model.nv
        out = {"qdd": slice(0, nv)}
        if self.torque_mode:
            for i, c in enumerate(_variable(contacts)):
                out[f"wrench/{c.surface}"] = slice(nv + 6 * i, nv + 6 * i + 6)
        return out

    def build_qp(self, tasks: list[Task], contacts: list[Contact], constraints: Sequence[LinearConstraint] = ()) -> QPProblem:
        """Assemble the matrices of this tick (pure: reads the model, tasks, contacts and the
        extra linear constraints on q̈ only)."""
        m, cfg = self.model, self.config
        nv = m.nv
        nf = 6 * len(_variable(contacts)) if self.torque_mode else 0
        n = nv + nf
        H = np.zeros((n, n))
        g = np.zeros(n)
        objectives = [t.objective() for t in tasks]
        objectives = [o for o in objectives if o.weights.shape[0]]
        if objectives:
            J = np.vstack([o.jacobian for o in objectives])
            r = np.concatenate([o.reference for o in objectives])
            w = np.concatenate([o.weights for o in objectives])
            WJ = w[:, None] * J
            H[:nv, :nv] = J.T @ WJ
            g[:nv] = -(WJ.T @ r)
        H[np.arange(nv), np.arange(nv)] += cfg.regularization

        eq_rows = [c.kinematic_rows(m) for c in contacts]
        A_eq = [np.hstack([A, np.zeros((A.shape[0], nf))]) for A, _ in eq_rows]
        b_eq = [b for _, b in eq_rows]
        G_rows: list[Array] = []
        h_rows: list[Array] = []
        lb = np.full(n, -np.inf)
        ub = np.full(n, np.inf)
        lb[:6], ub[:6] = -cfg.base_bound, cfg.base_bound
        lb[6:nv], ub[6:nv] = self.joint_acceleration_bounds()

        for extra in constraints:
            Gq, hq = extra.rows(m)
            if Gq.shape[0]:
                G_rows.append(np.hstack([Gq, np.zeros((Gq.shape[0], nf))]))
                h_rows.append(hq)

        if self.torque_mode:
            M, h = m.mass_matrix(), m.nonlinear_effects()
            for c in contacts:
                if c.measured_wrench is not None:
                    h = h - c.local_jacobian(m).T @ np.asarray(c.measured_wrench, dtype=float)
            T = np.zeros((nv, n))  # generalized forces τ_full = T x + h
            T[:, :nv] = M
            for i, c in enumerate(_variable(contacts)):
                fs = slice(nv + 6 * i, nv + 6 * i + 6)
                T[:, fs] = -c.local_jacobian(m).T
                Gf, hf = c.wrench_inequalities()
                Gi = np.zeros((Gf.shape[0], n))
                Gi[:, fs] = Gf
                G_rows.append(Gi)
                h_rows.append(hf)
            A_eq.append(T[:6])  # floating base: τ_base = 0
            b_eq.append(-h[:6])
            Tj, hj = T[6:], h[6:]
            if cfg.torque_limits:
                finite = np.isfinite(self._tau_max)
                G_rows += [Tj[finite], -Tj[finite]]
                h_rows += [self._tau_max[finite] - hj[finite], self._tau_max[finite] + hj[finite]]
            if cfg.torque_cost > 0.0:
                H += cfg.torque_cost * (Tj.T @ Tj)
                g += cfg.torque_cost * (Tj.T @ hj)
            H[np.arange(nv, n), np.arange(nv, n)] += cfg.force_regularization

        return QPProblem(
            H=H,
            g=g,
            A_eq=np.vstack(A_eq) if A_eq else np.zeros((0, n)),
            b_eq=np.concatenate(b_eq) if b_eq else np.zeros(0),
            G=np.vstack(G_rows) if G_rows else np.zeros((0, n)),
            h=np.concatenate(h_rows) if h_rows else np.zeros(0),
            lb=lb,
            ub=ub,
            layout=self.layout(contacts),
        )

    # ---- solving -------------------------------------------------------------------------
    def solve_qp(self, qp: QPProblem) -> Array:
        """x* of ``qp`` with the configured qp_solver; SolverError when none is found."""
        return solve_qp(qp, self.config.qp_solver)

    def solve(
        self, tasks: list[Task], contacts: list[Contact], constraints: Sequence[LinearConstraint] = ()
    ) -> tuple[Array, Array | None, dict[str, Array] | None]:
        qp = self.build_qp(tasks, contacts, constraints)
        x = self.solve_qp(qp)
        nv = self.model.nv
        qdd = x[:nv].copy()
        if not self.torque_mode:
            return qdd, None, None
        wrenches = {
            c.surface: x[qp.layout[f"wrench/{c.surface}"]].copy() if c.measured_wrench is None
            else np.asarray(c.measured_wrench, dtype=float).copy()
            for c in contacts
        }
        tau = self.model.mass_matrix() @ qdd + self.model.nonlinear_effects()
        for c in contacts:
            tau -= c.local_jacobian(self.model).T @ wrenches[c.surface]
        return qdd, tau[6:], wrenches


def _variable(contacts: list[Contact]) -> list[Contact]:
    """Contacts whose wrench is a QP variable (not a measured, known one)."""
    return [c for c in contacts if c.measured_wrench is None]


def solve_qp(qp: QPProblem, solver: str) -> Array:
    """Solve ``qp`` with a qpsolvers backend (``daqp``, ``quadprog``, ``proxqp``, ``osqp``)."""
    if solver not in _SOLVER_NAMES:
        raise SolverError(f"unknown qp_solver '{solver}' (choose from {', '.join(_SOLVER_NAMES)})")
    P, G, A = qp.H, qp.G, qp.A_eq
    lb, ub = qp.lb, qp.ub
    if solver in ("quadprog", "osqp"):
        # these take bounds as inequality rows; drop the infinite ones
        lb = np.where(np.isfinite(lb), lb, -1e20)
        ub = np.where(np.isfinite(ub), ub, 1e20)
    if solver == "osqp":
        import scipy.sparse as sp

        P = sp.csc_matrix(P)
        G = sp.csc_matrix(G) if G.shape[0] else G
        A = sp.csc_matrix(A) if A.shape[0] else A
    problem = qpsolvers.Problem(
        P,
        qp.g,
        G if qp.G.shape[0] else None,
        qp.h if qp.G.shape[0] else None,
        A if qp.A_eq.shape[0] else None,
        qp.b_eq if qp.A_eq.shape[0] else None,
        lb,
        ub,
    )
    try:
        with SOLVER_CALL:  # the raw solver call (the tick's floor, fsm_balance.control.timing)
            solution = qpsolvers.solve_problem(problem, solver=_SOLVER_NAMES[solver], **_SOLVER_OPTIONS[solver])
    except Exception as exc:  # every solver error becomes a SolverError
        raise SolverError(f"{solver} failed: {type(exc).__name__}: {exc}") from None
    if not solution.found or solution.x is None or not np.all(np.isfinite(solution.x)):
        raise SolverError(f"{solver} found no solution")
    return np.asarray(solution.x, dtype=float)
