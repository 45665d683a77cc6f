"""The native backend: the thesis' whole-body QP (eq. 3.4–3.20) on pinocchio, solved by qpsolvers.

:func:`build_qp` (pure) assembles the matrices of one tick, :func:`solve_qp` solves them (mink's
``build_ik`` / ``solve_ik``). Decision variable x = [q̈] (position mode) or [q̈, f_1 … f_nc]
(torque mode, f_i the surface-frame wrench of contact i when it has no measured wrench):

- objective: Σ_tasks w Jᵀ diag(dimWeight) J (weighted least squares of the acceleration tasks)
  + ``regularization`` ‖q̈‖²; torque mode adds ``force_regularization`` ‖f‖² and
  ``torque_cost`` ‖τ‖²;
- equalities: the contacts' kinematic rows (``Contact.kinematic_rows``); torque mode adds the
  floating-base rows (:class:`~fsm_balance.solver.limits.FloatingBase`, eq. 3.15–3.16);
- bounds: the base ±``base_bound`` (eq. 3.9–3.10) and the joints' velocity damper
  (:class:`~fsm_balance.solver.limits.JointLimits`, eq. 3.11–3.14);
- inequalities, in this order: the extra limits on q̈ (``QPSolver.add_constraint``); in torque
  mode each contact's wrench cone (:class:`~fsm_balance.solver.limits.ContactWrenchLimit`) and
  the torque limits (:class:`~fsm_balance.solver.limits.TorqueLimits`, eq. 3.17–3.20).
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import daqp
import numpy as np
import qpsolvers
from numpy.typing import NDArray

from fsm_balance.timing import SOLVER_CALL
from fsm_balance.errors import SolverError
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.config import QP_SOLVERS, ControlMode, SolverConfig
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.limits import (
    Constraint,
    ContactWrenchLimit,
    FloatingBase,
    JointLimits,
    LinearConstraint,
    TorqueLimits,
)
from fsm_balance.solver.problem import QPProblem
from fsm_balance.solver.task import Task

Array = NDArray[np.float64]

_SOLVER_OPTIONS: dict[str, dict[str, Any]] = {
    "quadprog": {},
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0, "backend": "dense"},
    "osqp": {"eps_abs": 1e-6, "eps_rel": 1e-6, "polishing": True, "max_iter": 20000, "verbose": False},
}


@dataclass(frozen=True)
class QPFormulation:
    """What :func:`build_qp` needs besides the tick's model, tasks and contacts."""

    config: SolverConfig
    torque_mode: bool
    joint_limits: JointLimits
    torque_limits: TorqueLimits | None  # None: position mode or ``torque_limits: false``

    @classmethod
    def of(cls, model: RobotModel, config: SolverConfig, control_mode: ControlMode, dt: float) -> QPFormulation:
        """The formulation for ``model``'s limits, ``dt`` [s] the control period."""
        torque_mode = control_mode == "torque"
        return cls(
            config=config,
            torque_mode=torque_mode,
            joint_limits=JointLimits(model, config.joint_limits, dt, config.base_bound),
            torque_limits=TorqueLimits(model.effort_limit) if torque_mode and config.torque_limits else None,
        )


def _variable(contacts: Sequence[Contact]) -> list[Contact]:
    """Contacts whose wrench is a QP variable (not a measured, known one)."""
    return [c for c in contacts if c.measured_wrench is None]


def layout(model: RobotModel, contacts: Sequence[Contact], torque_mode: bool) -> dict[str, slice]:
    """Names of the slices of x: ``qdd``, and ``wrench/<surface>`` per variable wrench (torque mode)."""
    nv = model.nv
    out = {"qdd": slice(0, nv)}
    if torque_mode:
        for i, c in enumerate(_variable(contacts)):
            out[f"wrench/{c.surface}"] = slice(nv + 6 * i, nv + 6 * i + 6)
    return out


def _task_objective(model: RobotModel, tasks: Sequence[Task], n: int, regularization: float) -> tuple[Array, Array]:
    """(H, g) of Σ w ‖J q̈ − r‖²_diag(dimWeight) + regularization ‖q̈‖² on an n-variable x."""
    nv = model.nv
    objectives = [o for o in (t.objective() for t in tasks) if o.weights.shape[0]]
    if objectives and n == nv:  # position mode: the products are H and g themselves
        J = np.vstack([o.jacobian for o in objectives])
        WJ = np.concatenate([o.weights for o in objectives])[:, None] * J
        H = J.T @ WJ
        g = -(WJ.T @ np.concatenate([o.reference for o in objectives]))
    else:
        H = np.zeros((n, n))
        g = np.zeros(n)
        if objectives:
            J = np.vstack([o.jacobian for o in objectives])
            WJ = np.concatenate([o.weights for o in objectives])[:, None] * J
            H[:nv, :nv] = J.T @ WJ
            g[:nv] = -(WJ.T @ np.concatenate([o.reference for o in objectives]))
    H.flat[: nv * (n + 1) : n + 1] += regularization  # the first nv diagonal entries
    return H, g


def build_qp(
    model: RobotModel,
    tasks: Sequence[Task],
    contacts: Sequence[Contact],
    formulation: QPFormulation,
    constraints: Sequence[LinearConstraint] = (),
) -> QPProblem:
    """The QP of this tick (see the module docstring). Pure: it reads the model, the tasks, the
    contacts and the limits and changes none of them (only their per-tick caches)."""
    cfg = formulation.config
    nv = model.nv
    columns = layout(model, contacts, formulation.torque_mode)
    n = nv + 6 * (len(columns) - 1)
    nf = n - nv
    H, g = _task_objective(model, tasks, n, cfg.regularization)

    eq_rows = [c.kinematic_rows(model) for c in contacts]
    A_eq = [A for A, _ in eq_rows] if nf == 0 else [np.hstack([A, np.zeros((A.shape[0], nf))]) for A, _ in eq_rows]
    b_eq = [b for _, b in eq_rows]
    lb = np.empty(n)
    ub = np.empty(n)
    lb[nv:], ub[nv:] = -np.inf, np.inf  # the wrenches (torque mode)
    lb[:6], ub[:6] = -cfg.base_bound, cfg.base_bound
    lb[6:nv], ub[6:nv] = formulation.joint_limits.bounds(model)

    inequalities: list[Constraint] = []
    for extra in constraints:
        rows = Constraint(*extra.rows(model))
        if rows.G.shape[0]:
            inequalities.append(rows.placed(slice(0, nv), n))

    if formulation.torque_mode:
        variable = _variable(contacts)
        wrench_columns = {c.surface: columns[f"wrench/{c.surface}"] for c in variable}
        dynamics = FloatingBase.of(model, contacts, wrench_columns, n)
        for c in variable:
            inequalities.append(ContactWrenchLimit.of(c).constraint().placed(wrench_columns[c.surface], n))
        base = dynamics.equality()
        A_eq.append(base.A)
        b_eq.append(base.b)
        if formulation.torque_limits is not None:
            inequalities.append(formulation.torque_limits.constraint(dynamics))
        if cfg.torque_cost > 0.0:
            Tj, bias_j = dynamics.joints()
            H += cfg.torque_cost * (Tj.T @ Tj)
            g += cfg.torque_cost * (Tj.T @ bias_j)
        H[np.arange(nv, n), np.arange(nv, n)] += cfg.force_regularization

    return QPProblem(
        H=H,
        g=g,
        A_eq=np.vstack(A_eq) if A_eq else np.zeros((0, n)),
        b_eq=np.concatenate(b_eq) if b_eq else np.zeros(0),
        G=np.vstack([c.G for c in inequalities]) if inequalities else np.zeros((0, n)),
        h=np.concatenate([c.h for c in inequalities]) if inequalities else np.zeros(0),
        lb=lb,
        ub=ub,
        layout=columns,
    )


_DAQP_FREE = -1e30  # daqp's "no lower bound" (as qpsolvers passes it)
_DAQP_EQUALITY = 5  # daqp's sense flag of an equality row


def _solve_daqp(qp: QPProblem) -> Array:
    """x* of ``qp`` by one ``daqp.solve`` call on the rows qpsolvers' daqp backend would build
    (bounds, then G x ≤ h, then A x = b as equality rows), so the result is the same."""
    n, ms, mineq, meq = qp.g.shape[0], qp.lb.shape[0], qp.G.shape[0], qp.A_eq.shape[0]
    A = np.empty((mineq + meq, n))
    A[:mineq] = qp.G
    A[mineq:] = qp.A_eq
    upper = np.concatenate([qp.ub, qp.h, qp.b_eq])
    lower = np.full(ms + mineq + meq, _DAQP_FREE)
    lower[:ms] = qp.lb
    sense = np.zeros(ms + mineq + meq, dtype=ctypes.c_int)
    sense[ms + mineq:] = _DAQP_EQUALITY
    try:
        with SOLVER_CALL:  # the raw solver call (the tick's floor, fsm_balance.timing)
            x, _, exitflag, _ = daqp.solve(qp.H, qp.g, A, upper, lower, sense, primal_start=None)
    except Exception as exc:  # every solver error becomes a SolverError
        raise SolverError(f"daqp failed: {type(exc).__name__}: {exc}") from None
    if exitflag <= 0 or not np.all(np.isfinite(x)):
        raise SolverError("daqp found no solution")
    return np.asarray(x, dtype=float)


def solve_qp(qp: QPProblem, solver: str) -> Array:
    """x* of ``qp`` with ``daqp`` (called directly, :func:`_solve_daqp`) or a qpsolvers backend
    (``quadprog``, ``proxqp``, ``osqp``); SolverError when none is found."""
    if solver not in QP_SOLVERS:
        raise SolverError(f"unknown qp_solver '{solver}' (choose from {', '.join(QP_SOLVERS)})")
    if solver == "daqp":
        return _solve_daqp(qp)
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
        with SOLVER_CALL:  # the raw solver call (the tick's floor, fsm_balance.timing)
            solution = qpsolvers.solve_problem(problem, solver=solver, **_SOLVER_OPTIONS[solver])
    except Exception as exc:  # every solver error becomes a SolverError
        raise SolverError(f"{solver} failed: {type(exc).__name__}: {exc}") from None
    if not solution.found or solution.x is None or not np.all(np.isfinite(solution.x)):
        raise SolverError(f"{solver} found no solution")
    return np.asarray(solution.x, dtype=float)


class NativeBackend:
    """pinocchio + qpsolvers behind the QPSolver facade: :func:`build_qp` then :func:`solve_qp`."""

    def __init__(self, model: RobotModel, formulation: QPFormulation) -> None:
        qp_solver = formulation.config.qp_solver
        if qp_solver not in qpsolvers.available_solvers:
            raise SolverError(
                f"qp_solver '{qp_solver}' is not installed (available: {', '.join(qpsolvers.available_solvers)})"
            )
        self.model = model
        self.formulation = formulation

    def on_add_task(self, task: Task) -> None:
        """Native tasks need no registration."""

    def on_remove_task(self, task: Task) -> None:
        """Native tasks need no registration."""

    def on_add_contact(self, contact: Contact) -> None:
        """Native contacts need no registration."""

    def on_remove_contact(self, contact: Contact) -> None:
        """Native contacts need no registration."""

    def solve(
        self, tasks: list[Task], contacts: list[Contact], constraints: Sequence[LinearConstraint] = ()
    ) -> tuple[Array, Array | None, dict[str, Array] | None]:
        """(q̈, τ, wrenches); τ and the wrenches are None in position mode."""
        model = self.model
        qp = build_qp(model, tasks, contacts, self.formulation, constraints)
        x = solve_qp(qp, self.formulation.config.qp_solver)
        qdd = x[: model.nv].copy()
        if not self.formulation.torque_mode:
            return qdd, None, None
        wrenches = {
            c.surface: x[qp.layout[f"wrench/{c.surface}"]].copy() if c.measured_wrench is None
            else np.asarray(c.measured_wrench, dtype=float).copy()
            for c in contacts
        }
        tau = model.mass_matrix() @ qdd + model.nonlinear_effects()
        for c in contacts:
            tau -= c.local_jacobian(model).T @ wrenches[c.surface]
        return qdd, tau[6:], wrenches
