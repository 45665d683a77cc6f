"""The task base class: error, Jacobian and Jdot·v in, weighted acceleration objective out.

A task (mink/pink style) describes a task-space quantity ``x(q)`` and its target. Subclasses
implement :meth:`Task.compute`, which fills for the current tick

- ``error`` e = target − x (k,), ``error_dot`` ė = target velocity − ẋ (k,),
- ``jacobian`` J (k, nv) with ẋ = J v, ``jdot_v`` (k,) with ẍ = J q̈ + J̇ v,
- ``feedforward`` the target acceleration (k,).

The base class turns that into mc_rtc's acceleration objective

    a_des = stiffness · e + damping · ė + feedforward
    w · (J q̈ − (a_des − J̇ v))ᵀ diag(dimWeight) (J q̈ − (a_des − J̇ v))

i.e. the QP Hessian block is ``w Jᵀ diag(dimWeight) J`` (the Tasks/mc_rtc convention: dimWeight
multiplies the squared residual, it is not squared itself). ``eval()`` / ``speed()`` are the
norms of ``e`` / ``ė`` for mc_rtc-style completion criteria.

Frame tasks express their rows in ``rows_rotation()`` axes (world, or the frame's own axes):
rows = Rᵀ · (world rows). The rotation is frozen for the tick, so ``jdot_v`` is Rᵀ times the
world bias; with a uniform dimWeight the choice changes nothing.

The PlaCo backend maps a task onto PlaCo tasks through ``placo_kind`` ("joints", "com",
"position", "orientation", "frame"): it reads :meth:`desired_acceleration` and the row weights
and feeds them to a PlaCo task with kp = kd = 0 (an acceleration task), so both backends see the
same objective. A task type with ``placo_kind = None`` is native-only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from fsm_balance.config.strict import Vec3, build, check, key, non_negative, ref
from fsm_balance.errors import ConfigError, Mark, UnknownNameError
from fsm_balance.fsm.api import Ctl
from fsm_balance.robot.module import rpy_to_matrix

if TYPE_CHECKING:
    from fsm_balance.robot.model import RobotModel
    from fsm_balance.telemetry import Logger

Array = NDArray[np.float64]
TASK_LABELS = ("eval", "speed", "weight", "stiffness")  # a task's log entry, tasks/<name>


@dataclass(frozen=True, kw_only=True)
class TaskConfig:
    """YAML keys common to every task type."""

    weight: float = field(default=1.0, metadata=check(non_negative))
    stiffness: float = field(default=1.0, metadata=check(non_negative))  # [1/s^2]
    damping: float | None = field(default=None, metadata=check(non_negative))  # [1/s], None: 2 sqrt(stiffness)
    dim_weight: float | tuple[float, ...] = field(default=1.0, metadata=key("dimWeight", check=non_negative))


@dataclass(frozen=True)
class TaskObjective:
    """One task's contribution: Σ_i weights_i (J_i q̈ − r_i)²."""

    jacobian: Array  # (k, nv)
    reference: Array  # (k,) r = a_des − J̇ v
    weights: Array  # (k,) weight · dimWeight


class Task:
    """Base class of every task type; see the module docstring."""

    Config: ClassVar[type[TaskConfig]] = TaskConfig
    fixed_dimension: ClassVar[int | None] = None  # rows, when the type alone fixes them (checked against dimWeight at load)

    @classmethod
    def dimension(cls, config: TaskConfig) -> int | None:
        """The task's row count from its config alone, or None when it needs the robot."""
        return cls.fixed_dimension
    placo_kind: ClassVar[str | None] = None

    def __init__(self, name: str, config: TaskConfig, model: RobotModel, ctl: Ctl = None) -> None:
        self.name = name
        self.config = config
        self.model = model
        self.ctl = ctl
        self.weight = float(config.weight)
        self.stiffness = float(config.stiffness)
        self.damping = 2.0 * math.sqrt(self.stiffness) if config.damping is None else float(config.damping)
        self._stamp = -1
        self._error = np.zeros(0)
        self._error_dot = np.zeros(0)
        self._jacobian = np.zeros((0, model.nv))
        self._jdot_v = np.zeros(0)
        self._feedforward = np.zeros(0)
        self._dim_weight = np.ones(0)

    def _init_dim_weight(self, dim: int) -> None:
        """Subclasses call this once their dimension is known (validates ``dimWeight``)."""
        dw = self.config.dim_weight
        if isinstance(dw, tuple):
            if len(dw) != dim:
                raise ConfigError(
                    f"task '{self.name}': dimWeight has {len(dw)} entries, the task has {dim} dimensions",
                    path="dimWeight",
                )
            self._dim_weight = np.array(dw, dtype=float)
        else:
            self._dim_weight = np.full(dim, float(dw))
        self._error = np.zeros(dim)
        self._error_dot = np.zeros(dim)
        self._feedforward = np.zeros(dim)

    # ---- what subclasses implement ---------------------------------------------------------
    def compute(self) -> None:
        """Fill ``_error``, ``_error_dot``, ``_jacobian``, ``_jdot_v`` (and ``_feedforward``)."""
        raise NotImplementedError

    # ---- cached evaluation -----------------------------------------------------------------
    def _refresh(self) -> None:
        if self._stamp != self.model.tick:
            self.compute()
            self._stamp = self.model.tick

    def invalidate(self) -> None:
        """Forget this tick's values (targets changed)."""
        self._stamp = -1

    @property
    def dim(self) -> int:
        return int(self._dim_weight.shape[0])

    def error(self) -> Array:
        """e = target − current (k,)."""
        self._refresh()
        return self._error

    def error_dot(self) -> Array:
        """ė = target velocity − current velocity (k,)."""
        self._refresh()
        return self._error_dot

    def jacobian(self) -> Array:
        """J (k, nv): task velocity = J v."""
        self._refresh()
        return self._jacobian

    def jdot_v(self) -> Array:
        """J̇ v (k,): task acceleration = J q̈ + J̇ v."""
        self._refresh()
        return self._jdot_v

    def feedforward(self) -> Array:
        """Target acceleration (k,)."""
        self._refresh()
        return self._feedforward

    def desired_acceleration(self) -> Array:
        """a_des = stiffness · e + damping · ė + feed-forward (k,)."""
        self._refresh()
        return self.stiffness * self._error + self.damping * self._error_dot + self._feedforward

    @property
    def dim_weight(self) -> Array:
        """dimWeight per row (k,) (including per-joint weights for the posture task)."""
        return self._dim_weight

    def row_weights(self) -> Array:
        """weight · dimWeight per row (k,)."""
        return self.weight * self._dim_weight

    def objective(self) -> TaskObjective:
        """The weighted least-squares rows this task adds to the QP."""
        self._refresh()
        return TaskObjective(self._jacobian, self.desired_acceleration() - self._jdot_v, self.row_weights())

    def eval(self) -> float:
        """‖e‖ (mc_rtc's eval(): completion criteria compare it to a threshold)."""
        return float(np.linalg.norm(self.error()))

    def speed(self) -> float:
        """‖ė‖ (mc_rtc's speed())."""
        return float(np.linalg.norm(self.error_dot()))

    # ---- live setters (panel, states) ------------------------------------------------------
    def reset(self) -> None:
        """Target = the current value (mc_rtc's reset()); subclasses override."""
        self.invalidate()

    def set_weight(self, weight: float) -> None:
        if not weight >= 0.0:
            raise ConfigError(f"task '{self.name}': weight must be >= 0, got {weight}")
        self.weight = float(weight)

    def set_stiffness(self, stiffness: float, damping: float | None = None) -> None:
        """Set the stiffness [1/s^2]; the damping becomes ``damping`` or the critical 2√stiffness."""
        if not stiffness >= 0.0:
            raise ConfigError(f"task '{self.name}': stiffness must be >= 0, got {stiffness}")
        self.stiffness = float(stiffness)
        self.set_damping(2.0 * math.sqrt(self.stiffness) if damping is None else damping)

    def set_damping(self, damping: float) -> None:
        if not damping >= 0.0:
            raise ConfigError(f"task '{self.name}': damping must be >= 0, got {damping}")
        self.damping = float(damping)

    def set_dim_weight(self, dim_weight: float | Array) -> None:
        dw = np.broadcast_to(np.asarray(dim_weight, dtype=float), (self.dim,)).copy()
        if np.any(dw < 0) or not np.all(np.isfinite(dw)):
            raise ConfigError(f"task '{self.name}': dimWeight must be finite and >= 0")
        self._dim_weight = dw

    # ---- PlaCo mapping ---------------------------------------------------------------------
    def placo_frame(self) -> str:
        """The robot frame of a position/orientation/frame task."""
        raise NotImplementedError

    def placo_joints(self) -> list[str]:
        """The joints of a "joints" task, in row order."""
        raise NotImplementedError

    def rows_rotation(self) -> Array:
        """R such that the task rows are Rᵀ · world rows (identity: world axes)."""
        return np.eye(3)

    # ---- telemetry (mc_rtc's addToLogger / removeFromLogger) -------------------------------
    def add_to_logger(self, logger: Logger) -> None:
        """Log ``tasks/<name>`` (labels eval, speed, weight, stiffness [1/s^2]: one row for the four
        in the run log); the solver calls this when the task is added (subclasses may add more
        entries under ``tasks/<name>/``)."""
        logger.add(self, f"tasks/{self.name}", self._logged, unit="-, -, -, 1/s^2", labels=TASK_LABELS)

    def remove_from_logger(self, logger: Logger) -> None:
        """Remove what :meth:`add_to_logger` added (the solver calls this when the task is removed)."""
        logger.remove(self)

    def _logged(self) -> tuple[float, float, float, float]:
        """The values of :data:`TASK_LABELS`."""
        return self._logged_eval(), self._logged_speed(), self.weight, self.stiffness

    def _logged_eval(self) -> float:
        """:meth:`eval`; the base class' norm without np.linalg.norm's overhead (~2 µs a call)."""
        if type(self).eval is Task.eval:
            e = self.error()
            return math.sqrt(float(np.dot(e, e)))
        return self.eval()

    def _logged_speed(self) -> float:
        if type(self).speed is Task.speed:
            d = self.error_dot()
            return math.sqrt(float(np.dot(d, d)))
        return self.speed()

    def summary(self) -> dict[str, Any]:
        """A plain snapshot for logs and the panel."""
        return {
            "name": self.name,
            "type": type(self).__name__,
            "weight": self.weight,
            "stiffness": self.stiffness,
            "damping": self.damping,
            "eval": self.eval(),
            "speed": self.speed(),
        }


@dataclass(frozen=True, kw_only=True)
class FrameTaskConfig(TaskConfig):
    """Keys shared by the frame tasks (position, orientation, transform)."""

    surface: str | None = field(default=None, metadata=ref("surface"))
    body: str | None = field(default=None, metadata=ref("body"))
    expressed_in: Literal["world", "local"] = "world"  # axes of the rows (and of dimWeight)

    def __check__(self) -> list[tuple[str, str]]:
        if (self.surface is None) == (self.body is None):
            return [("surface", "give exactly one of 'surface' (a robot surface) or 'body' (a robot body)")]
        return []


class FrameTask(Task):
    """A robot frame's pose against a world target; subclasses pick the rows.

    Rows 0–2 are the frame origin's position, rows 3–5 its orientation. Errors (world axes):
    ``e_p = p* − p`` [m] and ``e_R = log3(R* Rᵀ)`` [rad], the rotation vector turning the current
    orientation into the target (PlaCo's convention); ``ė = (v*, ω*) − (v, ω)``; the Jacobian is
    the frame's LOCAL_WORLD_ALIGNED Jacobian (the error's own derivative to first order, exact
    at the target). With ``expressed_in: local`` every 3-block is premultiplied by Rᵀ (current
    frame axes, frozen for the tick): e.g. ``Rᵀ e_R = log3(Rᵀ R*)``.
    """

    Config: ClassVar[type[TaskConfig]] = FrameTaskConfig
    rows: ClassVar[slice] = slice(0, 6)

    @classmethod
    def dimension(cls, config: TaskConfig) -> int | None:
        return cls.rows.stop - cls.rows.start

    def __init__(self, name: str, config: FrameTaskConfig, model: RobotModel, ctl: Ctl = None) -> None:
        super().__init__(name, config, model, ctl)
        self.frame = config.surface if config.surface is not None else str(config.body)
        model.frame_id(self.frame)
        self.expressed_in = config.expressed_in
        R, p = model.frame_pose(self.frame)
        self.target_rotation: Array = R  # world <- target
        self.target_position: Array = p  # [m]
        self.target_velocity: Array = np.zeros(6)  # (v* [m/s], ω* [rad/s]) world
        self.target_acceleration: Array = np.zeros(6)  # feed-forward (a* [m/s^2], ω̇* [rad/s^2]) world
        self._init_dim_weight(self.rows.stop - self.rows.start)

    def set_target_pose(self, rotation: Array | None = None, position: Array | None = None) -> None:
        """World target; None keeps that part."""
        if rotation is not None:
            self.target_rotation = np.array(rotation, dtype=float).reshape(3, 3)
        if position is not None:
            self.target_position = np.array(position, dtype=float).reshape(3)
        self.invalidate()

    def reset(self) -> None:
        """Target = the frame's current pose, zero target velocity and acceleration."""
        self.target_rotation, self.target_position = self.model.frame_pose(self.frame)
        self.target_velocity[:] = 0.0
        self.target_acceleration[:] = 0.0
        self.invalidate()

    def set_target_velocity(self, velocity: Array) -> None:
        """(6,) target twist (linear, angular), world axes; a 3-vector for position/orientation tasks."""
        self.target_velocity[self.rows] = np.asarray(velocity, dtype=float)
        self.invalidate()

    def set_target_acceleration(self, acceleration: Array) -> None:
        """Feed-forward acceleration of the task rows (world axes)."""
        self.target_acceleration[self.rows] = np.asarray(acceleration, dtype=float)
        self.invalidate()

    def rows_rotation(self) -> Array:
        if self.expressed_in == "local":
            return self.model.frame_pose(self.frame)[0]
        return np.eye(3)

    def placo_frame(self) -> str:
        return self.frame

    def compute(self) -> None:
        m, rows = self.model, self.rows
        R, p = m.frame_pose(self.frame)
        v, w = m.frame_velocity(self.frame)
        e = np.empty(6)
        e[:3] = self.target_position - p
        e[3:] = pin.log3(self.target_rotation @ R.T)
        e_dot = np.empty(6)
        e_dot[:3] = v
        e_dot[3:] = w
        e_dot = self.target_velocity - e_dot
        J = m.frame_jacobian(self.frame)
        b = m.frame_jdot_v(self.frame)
        ff = self.target_acceleration
        if self.expressed_in == "local":
            Rt = R.T
            e, e_dot, b, ff = (np.concatenate([Rt @ x[:3], Rt @ x[3:]]) for x in (e, e_dot, b, ff))
            J = np.vstack([Rt @ J[:3], Rt @ J[3:]])
        self._error = e[rows]
        self._error_dot = e_dot[rows]
        self._jacobian = J[rows]
        self._jdot_v = b[rows]
        self._feedforward = ff[rows]


@dataclass(frozen=True)
class PoseConfig:
    """A pose in YAML: ``{translation: [x, y, z] (m), rotation: [roll, pitch, yaw] (rad)}``."""

    translation: Vec3 = (0.0, 0.0, 0.0)
    rotation: Vec3 = (0.0, 0.0, 0.0)

    def matrix(self) -> Array:
        return rpy_to_matrix(self.rotation)


def build_task(
    cls: type[Task],
    name: str,
    raw: Any,
    model: RobotModel,
    ctl: Ctl = None,
    *,
    mark: Mark | None = None,
    path: str = "",
) -> Task:
    """Build ``cls.Config`` strictly from a (marked) YAML mapping and instantiate the task.

    Surface, body and joint names are checked against the robot module. Errors raised while
    constructing the task (names only the model knows, dimWeight sizes) get ``mark``/``path``.
    """
    mark = mark or getattr(raw, "mark", None) or Mark("<task>", 0)
    config = build(cls.Config, raw, mark=mark, path=path, ctx=model.module.names())
    try:
        return cls(name, config, model, ctl)
    except ConfigError as exc:
        if exc.mark is not None:
            raise
        sub = ".".join(p for p in (path, exc.path) if p)
        if isinstance(exc, UnknownNameError):
            raise UnknownNameError(exc.kind, exc.name, exc.options, mark=mark, path=sub) from None
        raise ConfigError(exc.detail, mark=mark, path=sub) from None


__all__ = [
    "FrameTask",
    "FrameTaskConfig",
    "PoseConfig",
    "Task",
    "TaskConfig",
    "TaskObjective",
    "build_task",
    "rpy_to_matrix",
]
