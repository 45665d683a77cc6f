"""The whole-body QP: its configuration, its matrices, its result and the solver facade.

    min_x ½ xᵀ H x + gᵀ x   s.t.   A_eq x = b_eq,   G x ≤ h,   lb ≤ x ≤ ub        (eq. 3.4)

with x = [q̈ (nv)] in position mode and x = [q̈ (nv), f_1 (6), …, f_nc (6)] in torque mode
(``QPProblem.layout`` names the slices). :class:`QPSolver` keeps the tasks and contacts and
delegates to a backend: ``native`` (pinocchio + qpsolvers, :mod:`fsm_balance.solver.native`) or
``placo`` (PlaCo's DynamicsSolver, :mod:`fsm_balance.solver.placo_backend`). ``build_qp()`` is
pure (it returns the matrices of the native formulation, whatever the backend) and ``solve()``
never raises on a numerical failure: it holds the previous command and counts the failure.

Control modes (SPEC §8): in **position** mode the QP is kinematic (tasks, contact constraints,
joint limits); the reported wrenches are then the minimum-norm distribution that balances the
floating-base dynamics for the QP's q̈, and τ the matching inverse dynamics (for logs). In
**torque** mode the wrenches are QP variables (friction pyramids, CoP, floating-base equation,
torque limits) and τ comes from the QP; add :func:`passivity_torque` (eq. 3.21).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from fsm_balance.config.strict import check, non_negative, positive
from fsm_balance.errors import SolverError
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.task import Task
from fsm_balance.telemetry import Logger

Array = NDArray[np.float64]

QP_SOLVERS = ("daqp", "quadprog", "proxqp", "osqp")


@dataclass(frozen=True, kw_only=True)
class JointLimitsConfig:
    """Velocity-damper joint limits (eq. 3.11–3.14)."""

    enabled: bool = True  # position and velocity limits (PlaCo: its own formulation)
    damper: float = field(default=0.5, metadata=check(positive))  # ζ [rad/s]
    interval: float = field(default=0.1, metadata=check(positive))  # q_i as a fraction of the range
    security: float = field(default=0.01, metadata=check(non_negative))  # q_s as a fraction of the range
    velocity_scale: float = field(default=1.0, metadata=check(positive))  # scales the URDF velocity limits

    def __check__(self) -> list[tuple[str, str]]:
        if self.security >= self.interval:
            return [("security", "must be smaller than 'interval'")]
        return []


@dataclass(frozen=True, kw_only=True)
class PostureTaskDefaults:
    """The FSM's always-present posture task (mc_rtc's FSM_posture)."""

    stiffness: float = field(default=1.0, metadata=check(non_negative))  # [1/s^2]
    damping: float | None = field(default=None, metadata=check(non_negative))  # [1/s]; None: 2 sqrt(stiffness)
    weight: float = field(default=10.0, metadata=check(non_negative))


@dataclass(frozen=True, kw_only=True)
class SolverConfig:
    """The ``solver:`` section of a scenario.

    The backends read these attributes by name (with these defaults when absent), so a
    scenario schema may define its own dataclass with a subset of them.
    """

    backend: Literal["native", "placo"] = "native"
    qp_solver: Literal["daqp", "quadprog", "proxqp", "osqp"] = "daqp"  # native backend only
    joint_limits: JointLimitsConfig = field(default_factory=JointLimitsConfig)
    torque_limits: bool = True  # torque mode (eq. 3.17–3.20)
    regularization: float = field(default=1e-6, metadata=check(non_negative))  # weight of ‖q̈‖²
    force_regularization: float = field(default=1e-5, metadata=check(non_negative))  # weight of ‖f‖² (torque)
    torque_cost: float = field(
        default=0.0, metadata=check(non_negative)
    )  # weight of ‖τ‖² (torque; PlaCo's default 1e-3)
    contact_stiffness: float = field(default=0.0, metadata=check(non_negative))  # [1/s^2] Baumgarte of new contacts
    contact_damping: float = field(default=0.0, metadata=check(non_negative))  # [1/s] Baumgarte of new contacts
    passivity_gain: float = field(default=1.0, metadata=check(non_negative))  # λ of eq. 3.21 [1/s] (10 chatters on pads at 5 ms)
    passivity_time_constant: float = field(default=0.05, metadata=check(non_negative))  # [s] α_r leaks to α (0: α_r = α + q̈ dt)
    base_bound: float = field(default=1e6, metadata=check(positive))  # |q̈_base| bound (eq. 3.9–3.10)
    posture: PostureTaskDefaults = field(default_factory=lambda: PostureTaskDefaults())  # the FSM's posture task


@dataclass(frozen=True)
class Settings:
    """The solver settings actually used (read from any config object, see SolverConfig)."""

    backend: str
    control_mode: str
    qp_solver: str
    joint_limits: bool
    damper: float
    interval: float
    security: float
    velocity_scale: float
    torque_limits: bool
    regularization: float
    force_regularization: float
    torque_cost: float
    contact_stiffness: float
    contact_damping: float
    passivity_gain: float
    base_bound: float

    @classmethod
    def of(cls, config: object | None, control_mode: str | None = None) -> Settings:
        ref = SolverConfig()
        config = ref if config is None else config
        limits = getattr(config, "joint_limits", ref.joint_limits)
        if isinstance(limits, bool):
            limits = JointLimitsConfig(enabled=limits)
        lim_ref = JointLimitsConfig()

        def get(name: str) -> object:
            return getattr(config, name, getattr(ref, name))

        def lim(name: str) -> float:
            return float(getattr(limits, name, getattr(lim_ref, name)))

        mode = control_mode if control_mode is not None else str(getattr(config, "control_mode", "position"))
        if mode not in ("position", "torque"):
            raise SolverError(f"control_mode must be 'position' or 'torque', got '{mode}'")
        backend = str(get("backend"))
        if backend not in ("native", "placo"):
            raise SolverError(f"unknown solver backend '{backend}' (choose native or placo)")
        qp_solver = str(get("qp_solver"))
        if qp_solver not in QP_SOLVERS:
            raise SolverError(f"unknown qp_solver '{qp_solver}' (choose from {', '.join(QP_SOLVERS)})")
        return cls(
            backend=backend,
            control_mode=mode,
            qp_solver=qp_solver,
            joint_limits=bool(getattr(limits, "enabled", True)),
            damper=lim("damper"),
            interval=lim("interval"),
            security=lim("security"),
            velocity_scale=lim("velocity_scale"),
            torque_limits=bool(get("torque_limits")),
            regularization=float(get("regularization")),  # type: ignore[arg-type]
            force_regularization=float(get("force_regularization")),  # type: ignore[arg-type]
            torque_cost=float(get("torque_cost")),  # type: ignore[arg-type]
            contact_stiffness=float(get("contact_stiffness")),  # type: ignore[arg-type]
            contact_damping=float(get("contact_damping")),  # type: ignore[arg-type]
            passivity_gain=float(get("passivity_gain")),  # type: ignore[arg-type]
            base_bound=float(get("base_bound")),  # type: ignore[arg-type]
        )


@dataclass
class QPProblem:
    """The QP in matrix form (dense); ``layout`` maps variable names to slices of x."""

    H: Array
    g: Array
    A_eq: Array
    b_eq: Array
    G: Array
    h: Array
    lb: Array
    ub: Array
    layout: dict[str, slice]

    @property
    def n(self) -> int:
        return int(self.g.shape[0])

    def objective(self, x: Array) -> float:
        return float(0.5 * x @ self.H @ x + self.g @ x)

    def violation(self, x: Array) -> float:
        """Largest constraint violation of x (equalities, inequalities, bounds)."""
        parts = [0.0]
        if self.A_eq.shape[0]:
            parts.append(float(np.abs(self.A_eq @ x - self.b_eq).max()))
        if self.G.shape[0]:
            parts.append(float((self.G @ x - self.h).max()))
        parts.append(float((self.lb - x).max()))
        parts.append(float((x - self.ub).max()))
        return max(parts)


@dataclass
class SolveResult:
    """One tick's solution. ``wrenches``: per contact surface, environment on robot, surface frame."""

    qdd: Array  # (nv,) [m/s^2, rad/s^2] base (LOCAL) then joints
    tau: Array  # (nv - 6,) joint torques [N.m]
    wrenches: dict[str, Array]  # (6,) force [N], torque [N.m]
    success: bool
    solve_time: float  # [s] wall time of solve()
    message: str = ""


class LinearConstraint(Protocol):
    """Extra inequality rows on q̈ a state adds to the QP (e.g. predicted-wrench limits)."""

    name: str

    def rows(self, model: RobotModel) -> tuple[Array, Array]:
        """(G (k, nv), h (k,)) with G q̈ ≤ h for this tick."""
        ...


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

    ``QPSolver(model, config, control_mode, dt, env_surfaces)``: ``config`` is a
    :class:`SolverConfig` (or any object with some of its attributes), ``control_mode`` overrides
    ``config.control_mode``, ``dt`` [s] is the control period (velocity-damper horizon),
    ``env_surfaces`` maps environment surface names to ``(R, p, (length, width))``; when given,
    contacts added from specs must name one of them. With a ``logger``, every task logs its
    eval/speed/weight/stiffness while it is in the solver (:meth:`Task.add_to_logger`).
    """

    def __init__(
        self,
        model: RobotModel,
        config: object | None = None,
        control_mode: str | None = None,
        dt: float = 0.005,
        env_surfaces: Mapping[str, tuple[Array, Array, tuple[float, float]]] | None = None,
        logger: Logger | None = None,
    ) -> None:
        if not dt > 0.0:
            raise SolverError(f"the control period must be > 0, got {dt}")
        self.model = model
        self.config = config
        self.settings = Settings.of(config, control_mode)
        self.control_mode = self.settings.control_mode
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
        from fsm_balance.solver.native import NativeBackend

        self._native = NativeBackend(model, self.settings, self.dt)
        self.backend: Backend
        if self.settings.backend == "placo":
            from fsm_balance.solver.placo_backend import PlacoBackend

            self.backend = PlacoBackend(model, self.settings, self.dt)
        else:
            self.backend = self._native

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

    def has_task(self, name: str) -> bool:
        return name in self._tasks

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
            stiffness=self.settings.contact_stiffness,
            damping=self.settings.contact_damping,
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
        if self.settings.backend != "native":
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
        return self._native.build_qp(self.tasks, self.contacts, self.constraints)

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
            tau = tau + passivity_torque(self.model, v_ref, self.settings.passivity_gain)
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
    "QP_SOLVERS",
    "JointLimitsConfig",
    "LinearConstraint",
    "QPProblem",
    "QPSolver",
    "Settings",
    "SolveResult",
    "SolverConfig",
    "passivity_torque",
    "static_distribution",
]
