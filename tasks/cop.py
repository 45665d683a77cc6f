"""``cop``: foot damping control — a surface admittance task tracking a target CoP and force.

mc_rtc's ``CoPTask`` (an ``AdmittanceTask``): each tick the wrench error
``Δw = w_measured − w_target`` (environment on robot, surface frame, about the surface origin,
DESIGN.md) becomes a surface-frame velocity ``v = A ∘ Δw`` (clamped to ``max_velocity``, then
low-pass filtered: ``v ← g v + (1 − g) v_new``) which moves the target pose (in the surface's
own axes) and is tracked as the target velocity, together with a feed-forward surface-frame
velocity set by the owner (the stabilizer's force-difference and vertical-drift control).
The target wrench of a target CoP (x, y) and force f is ``τ = (y f_z, −x f_z, 0)``.

On a position-controlled robot standing on a rigid floor the foot cannot turn: the tilt of
the control model's foot becomes ankle servo torque, i.e. force control through the servo
stiffness. The rows are those of a ``transform`` task (world axes).

    type: cop
    surface: LeftFoot
    weight: 1.0e5
    stiffness: 1.0                    # [1/s^2] pull back to the target pose
    damping: 100.0                    # [1/s] velocity tracking (damping · dt well below 1)
    admittance: {couple: [0.01, 0.01, 0.0], force: [0.0, 0.0, 0.0]}   # [rad/(s.N.m)], [m/(s.N)]
    target_cop: [0.0, 0.0]            # [m] surface frame
    target_force: [0.0, 0.0, 300.0]   # [N] surface frame
    max_velocity: {angular: [0.3, 0.3, 0.3], linear: [0.1, 0.1, 0.1]}   # [rad/s], [m/s]
    velocity_filter_gain: 0.8
    edge_margin: 0.005                # [m] freeze while the CoP is this close to the edge (None: never)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import pinocchio as pin

from fsm_balance.config.strict import Vec3, check, non_negative
from fsm_balance.errors import ConfigError
from fsm_balance.fsm.api import Ctl
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import Array, FrameTask, FrameTaskConfig, TaskConfig

DEFAULT_DT = 0.005  # [s] admittance step without a controller (tests, tools)


def _unit_interval(value: float) -> str | None:
    return None if 0.0 <= value < 1.0 else "must be in [0, 1)"


@dataclass(frozen=True, kw_only=True)
class AdmittanceGains:
    """Per-axis admittance of the surface (surface axes)."""

    couple: Vec3 = field(default=(0.0, 0.0, 0.0), metadata=check(non_negative))  # [rad/(s.N.m)]
    force: Vec3 = field(default=(0.0, 0.0, 0.0), metadata=check(non_negative))  # [m/(s.N)]


@dataclass(frozen=True, kw_only=True)
class MaxVelocity:
    angular: Vec3 = field(default=(0.3, 0.3, 0.3), metadata=check(non_negative))  # [rad/s]
    linear: Vec3 = field(default=(0.1, 0.1, 0.1), metadata=check(non_negative))  # [m/s]


@dataclass(frozen=True, kw_only=True)
class CoPConfig(FrameTaskConfig):
    weight: float = field(default=1.0e5, metadata=check(non_negative))
    stiffness: float = field(default=1.0, metadata=check(non_negative))  # [1/s^2]
    damping: float | None = field(default=100.0, metadata=check(non_negative))  # [1/s] (mc_rtc's 300 lifts JVRC-1's feet at 5 ms)
    admittance: AdmittanceGains = field(default_factory=AdmittanceGains)
    target_cop: tuple[float, float] = (0.0, 0.0)  # [m] surface frame
    target_force: Vec3 = (0.0, 0.0, 0.0)  # [N] surface frame
    max_velocity: MaxVelocity = field(default_factory=MaxVelocity)
    velocity_filter_gain: float = field(default=0.8, metadata=check(_unit_interval))
    # [m] no admittance while the measured CoP is this close to the sole's edge (the foot tips
    # about that edge and the CoP no longer measures the ankle torque); None: always (mc_rtc)
    edge_margin: float | None = field(default=None, metadata=check(non_negative))

    def __check__(self) -> list[tuple[str, str]]:
        if self.surface is None:
            return [("surface", "a cop task needs a robot 'surface' with a force sensor")]
        return super().__check__()


class CoPTask(FrameTask):
    """Admittance (damping) control of a surface's CoP and force; see the module docstring."""

    Config: ClassVar[type[TaskConfig]] = CoPConfig
    placo_kind: ClassVar[str | None] = "frame"
    rows: ClassVar[slice] = slice(0, 6)

    def __init__(self, name: str, config: CoPConfig, model: RobotModel, ctl: Ctl = None) -> None:
        super().__init__(name, config, model, ctl)
        sensed = {fs.surface for fs in model.module.config.force_sensors.values()}
        if self.frame not in sensed:
            raise ConfigError(f"task '{name}': surface '{self.frame}' has no force sensor", path="surface")
        self.dt = float(getattr(ctl, "dt", DEFAULT_DT))  # [s] admittance integration step
        self.admittance_couple = np.array(config.admittance.couple, dtype=float)
        self.admittance_force = np.array(config.admittance.force, dtype=float)
        self.max_angular = np.array(config.max_velocity.angular, dtype=float)
        self.max_linear = np.array(config.max_velocity.linear, dtype=float)
        self.filter_gain = float(config.velocity_filter_gain)
        self.edge_margin = config.edge_margin  # [m]
        self.half_extents = model.module.surfaces[self.frame].half_extents  # [m]
        self.tipping = False  # the admittance is frozen this tick (CoP at the edge)
        self.target_cop = np.array(config.target_cop, dtype=float)  # [m]
        self.target_force = np.array(config.target_force, dtype=float)  # [N]
        self.admittance_velocity = np.zeros(6)  # (linear, angular) surface frame, filtered
        self.feedforward_velocity = np.zeros(6)  # (linear [m/s], angular [rad/s]) surface frame
        self.wrench_error = np.zeros(6)  # (force, torque) measured − target
        self._updated_tick = -1

    # ---- targets -------------------------------------------------------------------------
    def set_target_wrench(self, cop: Array, force: Array) -> None:
        """Target CoP (x, y) [m] and force [N], both in the surface frame."""
        self.target_cop = np.asarray(cop, dtype=float).reshape(2).copy()
        self.target_force = np.asarray(force, dtype=float).reshape(3).copy()

    def target_wrench(self) -> tuple[Array, Array]:
        """(force [N], torque [N.m]) of the target CoP and force, surface frame."""
        fz = self.target_force[2]
        return self.target_force.copy(), np.array([self.target_cop[1] * fz, -self.target_cop[0] * fz, 0.0])

    def measured_wrench(self) -> tuple[Array, Array] | None:
        """(force, torque) measured at the surface (surface frame), None without a measurement."""
        getter = getattr(self.ctl, "measured_wrench", None)
        w = getter(self.frame) if getter is not None else None
        if w is None:
            return None
        return np.asarray(w[0], dtype=float), np.asarray(w[1], dtype=float)

    def measured_cop(self) -> Array:
        """Measured CoP (x, y) [m] in the surface frame (NaN without normal force)."""
        w = self.measured_wrench()
        if w is None or w[0][2] <= 1e-9:
            return np.array([np.nan, np.nan])
        f, t = w
        return np.array([-t[1] / f[2], t[0] / f[2]])

    def set_feedforward_velocity(self, linear: Array, angular: Array) -> None:
        """Surface-frame velocity added to the admittance velocity [m/s, rad/s]."""
        self.feedforward_velocity = np.concatenate([np.asarray(linear, float).reshape(3), np.asarray(angular, float).reshape(3)])
        self.invalidate()

    def reset(self) -> None:
        super().reset()
        self.admittance_velocity[:] = 0.0
        self.feedforward_velocity[:] = 0.0
        self.wrench_error[:] = 0.0

    # ---- the admittance step -------------------------------------------------------------
    def update(self) -> None:
        """One admittance step (once per tick; compute() calls it when the owner did not)."""
        self._updated_tick = self.model.tick
        w = self.measured_wrench()
        f_t, t_t = self.target_wrench()
        if w is None:
            self.wrench_error[:] = 0.0
        else:
            self.wrench_error = np.concatenate([w[0] - f_t, w[1] - t_t])
        self.tipping = self._at_edge()
        if self.tipping:
            self.wrench_error[:] = 0.0
        lin = np.clip(self.admittance_force * self.wrench_error[:3], -self.max_linear, self.max_linear)
        ang = np.clip(self.admittance_couple * self.wrench_error[3:], -self.max_angular, self.max_angular)
        g = self.filter_gain
        self.admittance_velocity = g * self.admittance_velocity + (1.0 - g) * np.concatenate([lin, ang])
        dt = self.dt
        R_t = self.target_rotation
        self.target_position = self.target_position + R_t @ (dt * self.admittance_velocity[:3])
        self.target_rotation = R_t @ pin.exp3(dt * self.admittance_velocity[3:])
        R = self.model.frame_pose(self.frame)[0]
        v_local = self.admittance_velocity + self.feedforward_velocity
        self.target_velocity = np.concatenate([R @ v_local[:3], R @ v_local[3:]])
        self.invalidate()

    def _at_edge(self) -> bool:
        """True when ``edge_margin`` is set and the measured CoP is that close to the sole's edge."""
        if self.edge_margin is None:
            return False
        cop = self.measured_cop()
        if not np.all(np.isfinite(cop)):
            return True
        hx, hy = self.half_extents
        return bool(abs(cop[0]) > hx - self.edge_margin or abs(cop[1]) > hy - self.edge_margin)

    def compute(self) -> None:
        if self._updated_tick != self.model.tick:
            self.update()
        super().compute()

    def summary(self) -> dict[str, Any]:
        out = super().summary()
        out.update({"target_cop": self.target_cop.tolist(), "target_force": self.target_force.tolist(),
                    "measured_cop": self.measured_cop().tolist()})
        return out


TASKS = {"cop": CoPTask}
