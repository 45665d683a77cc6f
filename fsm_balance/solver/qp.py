"""The whole-body QP facade: :class:`QPSolver`, its result, and the dynamics helpers around it.

    min_x ½ xᵀ H x + gᵀ x   s.t.   A_eq x = b_eq,   G x ≤ h,   lb ≤ x ≤ ub        (eq. 3.4)

with x = [q̈ (nv)] in position mode and x = [q̈ (nv), f_1 (6), …, f_nc (6)] in torque mode
(``QPProblem.layout`` names the slices). :class:`QPSolver` keeps the tasks, contacts and extra
limits and delegates to a backend: ``native`` (pinocchio + qpsolvers, :mod:`fsm_balance.solver.native`)
or ``placo`` (PlaCo's DynamicsSolver, :mod:`fsm_balance.solver.placo_backend`). ``build_qp()``
returns the matrices of the native formulation whatever the backend (the pure
:func:`fsm_balance.solver.native.build_qp`), and ``solve()`` never raises on a numerical
failure: it holds the previous command and counts the failure.

Control modes (SPEC §8): in **position** mode the QP is kinematic (tasks, contact constraints,
joint limits); the reported wrenches are then the minimum-norm distribution that balances the
floating-base dynamics for the QP's q̈, and τ the matching inverse dynamics (for logs). In
**torque** mode the wrenches are QP variables (friction pyramids, CoP, floating-base equation,
torque limits) and τ comes from the QP; add :func:`passivity_torque` (eq. 3.21).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, get_args

import numpy as np
from numpy.typing import NDArray

from fsm_balance.errors import SolverError
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.config import ControlMode, SolverConfig
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.limits import LinearConstraint
from fsm_balance.solver.native import NativeBackend, QPFormulation, build_qp
from fsm_balance.solver.problem import QPProblem
from fsm_balance.solver.task import Task
from fsm_balance.telemetry import Logger

Array = NDArray[np.float64]


@dataclass
class SolveResult:
    """One tick's solution. ``wrenches``: per contact surface, environment on robot, surface frame."""

    qdd: Array  # (nv,) [m/s^2, rad/s^2] base (LOCAL) then joints
    tau: Array  # (nv - 6,) joint torques [N.m]
    wrenches: dict[str, Array]  # (6,) force [N], torque [N.m]
    success: bool
    solve_time: float  # [s] wall time of solve()
    message: str = ""


class Backend(Protocol):
    """What QPSolver needs from a backend."""

    def solve(
        self, tasks: list[Task], contacts: list[Contact], constraints: Sequence[LinearConstraint] = ()
    ) -> tuple[Array, Array | None, dict[str, Array] | None]:
        """(q̈, τ or None, wrenches or None); raises SolverError on failure."""
        ...

    def on_add_task(self, task: Task) -> None: ...

    def on_remove_task(self, task: Task) -> None: ...

    def on_add_contact(self, contact: Contact) -> None: ...

    def on_remove_contact(self, contact: Contact) -> None: ...


class QPSolver:
    """The solver facade the controller and the states use.

    ``QPSolver(model, config, control_mode, dt, env_surfaces)``: ``config`` is the scenario's
    :class:`SolverConfig` (default: all defaults), ``control_mode`` position | torque, ``dt`` [s]
    the control period (velocity-damper horizon), ``env_surfaces`` maps environment surface
    names to ``(R, p, (length, width))``; when given, contacts added from specs must name one
    of them.
    With a ``logger``, every task logs its eval/speed/weight/stiffness while it is in the solver
    (:meth:`Task.add_to_logger`).
    """

    def __init__(
        self,
        model: RobotModel,
        config: SolverConfig | None = None,
        control_mode: ControlMode = "position",
        dt: float = 0.005,
        env_surfaces: Mapping[str, tuple[Array, Array, tuple[float, float]]] | None = None,
        logger: Logger | None = None,
    ) -> None:
        if not dt > 0.0:
            raise SolverError(f"the control period must be > 0, got {dt}")
        if control_mode not in get_args(ControlMode):
            raise SolverError(f"control_mode must be 'position' or 'torque', got '{control_mode}'")
        self.model = model
        self.config = SolverConfig() if config is None else config
        self.control_mode = control_mode
        self.dt = float(dt)
        self.env_surfaces = dict(env_surfaces or {})
        self.logger = logger  # tasks log themselves here while they are in the solver (add_to_logger)
        self._tasks: dict[str, Task] = {}
        self._contacts: dict[str, Contact] = {}
        self._constraints: dict[str, LinearConstraint] = {}
        self.failures = 0
        self.last: SolveResult = SolveResult(
            qdd=np.zeros(model.nv), tau=np.zeros(model.n_joints), wrenches={}, success=True, solve_time=0.0
        )
        self._formulation = QPFormulation.of(model, self.config, control_mode, self.dt)
        self.backend: Backend
        if self.config.backend == "native":
            self.backend = NativeBackend(model, self._formulation)
        elif self.config.backend == "placo":
            from fsm_balance.solver.placo_backend import PlacoBackend  # PlaCo's C++ module loads only when used

            self.backend = PlacoBackend(model, self.config, control_mode, self.dt)
        else:
            raise SolverError(f"unknown solver backend '{self.config.backend}' (choose native or placo)")

    # ---- tasks and contacts --------------------------------------------------------------
    def add_task(self, task: Task) -> None:
        if task.name in self._tasks:
            raise SolverError(f"a task named '{task.name}' is already in the solver")
        self.backend.on_add_task(task)
        self._tasks[task.name] = task
        if self.logger is not None:
            task.add_to_logger(self.logger)

    def remove_task(self, task: Task | str) -> None:
        name = task if isinstance(task, str) else task.name
        removed = self._tasks.pop(name, None)
        if removed is None:
            raise SolverError(f"no task named '{name}' in the solver")
        self.backend.on_remove_task(removed)
        if self.logger is not None:
            removed.remove_from_logger(self.logger)

    @property
    def tasks(self) -> list[Task]:
        return list(self._tasks.values())

    def add_contact(self, contact: Contact | Any) -> Contact:
        """Add (or replace) the contact of a robot surface.

        ``contact`` is a :class:`Contact`, or a spec with ``robot_surface`` (and optionally
        ``env_surface``, ``dof``, ``friction``): the contact then holds the surface where it is
        now, with the solver's default Baumgarte gains.
        """
        if not isinstance(contact, Contact):
            contact = self.contact_from_spec(contact)
        if not self.model.has_frame(contact.surface):
            raise SolverError(f"contact surface '{contact.surface}' is not a frame of the robot")
        if contact.surface in self._contacts:
            self.remove_contact(contact.surface)
        self.backend.on_add_contact(contact)
        self._contacts[contact.surface] = contact
        return contact

    def contact_from_spec(self, spec: Any) -> Contact:
        """A Contact for an mc_rtc-like spec (robot_surface, env_surface, dof, friction)."""
        surface = getattr(spec, "robot_surface", None) or getattr(spec, "r1_surface", None)
        if surface is None:
            raise SolverError(f"cannot make a contact from {spec!r}: it names no robot surface")
        if surface not in self.model.module.surfaces:
            raise SolverError(f"contact: '{surface}' is not a surface of robot '{self.model.module.name}'")
        env = str(getattr(spec, "env_surface", getattr(spec, "r2_surface", "")) or "")
        if self.env_surfaces and env not in self.env_surfaces:
            raise SolverError(f"contact: unknown environment surface '{env}' (known: {', '.join(sorted(self.env_surfaces))})")
        return Contact.at_current_pose(
            self.model,
            surface,
            env_surface=env,
            dof=tuple(float(d) for d in getattr(spec, "dof", (1.0,) * 6)),
            friction=float(getattr(spec, "friction", 0.7)),
            stiffness=self.config.contact_stiffness,
            damping=self.config.contact_damping,
        )

    def remove_contact(self, contact: Contact | str | Any) -> None:
        if isinstance(contact, str):
            name = contact
        elif isinstance(contact, Contact):
            name = contact.surface
        else:
            name = getattr(contact, "robot_surface", None) or getattr(contact, "r1_surface", "")
        removed = self._contacts.pop(name, None)
        if removed is None:
            raise SolverError(f"no contact on surface '{name}' in the solver")
        self.backend.on_remove_contact(removed)

    def add_constraint(self, constraint: LinearConstraint) -> None:
        """Extra linear inequalities on q̈ (native backend only: PlaCo has no generic rows)."""
        if self.config.backend != "native":
            raise SolverError(f"constraint '{constraint.name}' needs the native backend (solver.backend: native)")
        self._constraints[constraint.name] = constraint

    def has_constraint(self, name: str) -> bool:
        return name in self._constraints

    def remove_constraint(self, name: str) -> None:
        self._constraints.pop(name, None)

    @property
    def constraints(self) -> list[LinearConstraint]:
        return list(self._constraints.values())

    def has_contact(self, surface: str) -> bool:
        return surface in self._contacts

    def contact(self, surface: str) -> Contact:
        try:
            return self._contacts[surface]
        except KeyError:
            raise SolverError(f"no contact on surface '{surface}' in the solver") from None

    @property
    def contacts(self) -> list[Contact]:
        return list(self._contacts.values())

    # ---- solving -------------------------------------------------------------------------
    def build_qp(self) -> QPProblem:
        """The QP of the current tick in matrix form (native formulation); no solver is called."""
        return build_qp(self.model, self.tasks, self.contacts, self._formulation, self.constraints)

    def solve(self) -> SolveResult:
        """Solve this tick's QP; on failure hold the previous command (and count it)."""
        start = time.perf_counter()
        contacts = self.contacts
        try:
            qdd, tau, wrenches = self.backend.solve(self.tasks, contacts, self.constraints)
            if not np.all(np.isfinite(qdd)):
                raise SolverError("the QP returned non-finite accelerations")
            if tau is None or wrenches is None:
                tau, wrenches = static_distribution(self.model, contacts, qdd)
        except (SolverError, np.linalg.LinAlgError, RuntimeError) as exc:  # RuntimeError: PlaCo's C++ errors
            self.failures += 1
            held = self.last
            self.last = SolveResult(
                qdd=held.qdd.copy(),
                tau=held.tau.copy(),
                wrenches={k: w.copy() for k, w in held.wrenches.items()},
                success=False,
                solve_time=time.perf_counter() - start,
                message=str(exc),
            )
            return self.last
        self.last = SolveResult(qdd, tau, wrenches, True, time.perf_counter() - start)
        return self.last

    def torque_command(
        self,
        q: Array | None = None,
        v: Array | None = None,
        qdd: Array | None = None,
        result: SolveResult | None = None,
        v_ref: Array | None = None,
    ) -> Array:
        """Joint torques of torque mode: the QP's τ plus the passivity term (eq. 3.21) [N.m].

        ``v_ref`` is the reference velocity α_r the controller integrates from q̈ (None: no
        passivity term). The model must hold the state the QP ran on (``q``, ``v`` are checked).
        """
        result = result or self.last
        for name, given, held in (("q", q, self.model.q), ("v", v, self.model.v)):
            if given is not None and not np.allclose(given, held, atol=1e-12, rtol=0.0):
                raise SolverError(f"torque_command: {name} differs from the model's state; update the model first")
        tau = np.array(result.tau, dtype=float)
        if v_ref is not None:
            tau = tau + passivity_torque(self.model, v_ref, self.config.passivity_gain)
        return tau


def static_distribution(model: RobotModel, contacts: Iterable[Contact], qdd: Array) -> tuple[Array, dict[str, Array]]:
    """(τ, wrenches) balancing the dynamics for q̈: min-norm wrenches solving the floating-base rows.

    ``M_B q̈ + h_B = Σ J_c,Bᵀ f`` (eq. 3.15–3.16) in the least-squares, minimum-norm sense with
    the torques scaled by each surface's half length (so moments and forces weigh alike at the
    sole's edge); τ = (M q̈ + h − Σ J_cᵀ f)_joints.
    """
    contacts = list(contacts)
    M, h = model.mass_matrix(), model.nonlinear_effects()
    generalized = M @ qdd + h
    if not contacts:
        return generalized[6:].copy(), {}
    jacs = [c.local_jacobian(model) for c in contacts]
    scales = [max(0.5 * max(c.size), 0.05) for c in contacts]  # [m]
    JB = np.empty((6 * len(contacts), 6))  # rows of the scaled wrenches, columns of the base
    for i, (J, s) in enumerate(zip(jacs, scales, strict=True)):
        JB[6 * i : 6 * i + 3] = J[:3, :6]
        JB[6 * i + 3 : 6 * i + 6] = s * J[3:, :6]
    # minimum-norm solution of JBᵀ f = (M q̈ + h)_B: JBᵀ has full row rank (one 6D contact spans the base)
    f_scaled = JB @ np.linalg.solve(JB.T @ JB, generalized[:6])
    wrenches: dict[str, Array] = {}
    tau = generalized
    for i, (c, J, s) in enumerate(zip(contacts, jacs, scales, strict=True)):
        f = f_scaled[6 * i : 6 * i + 6].copy()
        f[3:] *= s
        wrenches[c.surface] = f
        tau -= J.T @ f
    return tau[6:], wrenches


def passivity_torque(model: RobotModel, alpha_ref: Array, lam: float) -> Array:
    """δτ = (C + λ H)(α_r − α), joint rows (eq. 3.21) [N.m].

    ``alpha_ref`` is the reference velocity α_r the controller integrates from the QP's q̈;
    α = model.v; H = M (armature included); λ [1/s].
    """
    dv = np.asarray(alpha_ref, dtype=float) - model.v
    return ((model.coriolis_matrix() + lam * model.mass_matrix()) @ dv)[6:]


__all__ = [
    "Backend",
    "LinearConstraint",
    "QPProblem",
    "QPSolver",
    "SolveResult",
    "SolverConfig",
    "passivity_torque",
    "static_distribution",
]
