"""``contact_acceleration``: a pure acceleration task on a contact surface (thesis eq. 3.7–3.8).

The compliant balance LQR commands each contact's acceleration in the CoM frame
(``p̈`` of the contact relative to the CoM in base axes, ``ω̇_cb`` in base axes). This task
turns that into a world-frame target with eq. 5.5–5.6,

    p̈_c = R_b p̈ − S(ω_b)² (p_c − c) + S(ω̇_b)(p_c − c) + 2 S(ω_b)(ṗ_c − ċ) + c̈
    ω̇_c = R_b ω̇_cb + S(ω_b)(ω_c − ω_b) + ω̇_b

using the QP robot's own state and the CoM / base accelerations the low-weight PD tasks of
eq. 5.7–5.8 ask for, and tracks it with stiffness = damping = 0 (the residual is
``J q̈ + J̇ v − a*``), which PlaCo sees as a frame task with kp = kd = 0 and feed-forward.

    type: contact_acceleration
    surface: RightFoot
    weight: 1.0e4
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from fsm_balance.config.strict import check, non_negative
from fsm_balance.fsm.api import Ctl
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import Array, FrameTask, FrameTaskConfig, TaskConfig


def skew(w: Array) -> Array:
    """S(w), S(w) x = w × x."""
    w0, w1, w2 = np.asarray(w, dtype=float).tolist()
    return np.array([[0.0, -w2, w1], [w2, 0.0, -w0], [-w1, w0, 0.0]])


def cross(a: Array, b: Array) -> Array:
    """a × b of two 3-vectors; the same products and differences as ``np.cross`` (bit-identical),
    without its axis handling (~10 us a call)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def base_state(model: RobotModel) -> tuple[Array, Array]:
    """(R_b world <- base, ω_b [rad/s] world) of the free-flyer."""
    R = model.base_rotation()
    return R, R @ model.v[3:6]


def com_frame_to_world(model: RobotModel, surface: str, pddot_b: Array, wdot_cb: Array,
                       com_acc: Array, base_wdot: Array) -> tuple[Array, Array]:
    """Eq. 5.5–5.6: CoM-frame contact accelerations → world (linear [m/s²], angular [rad/s²])."""
    R, w = base_state(model)
    _, p = model.frame_pose(surface)
    v, wc = model.frame_velocity(surface)
    c, cd = model.com(), model.com_velocity()
    r = p - c
    Sw = skew(w)
    lin = R @ pddot_b - Sw @ Sw @ r + skew(base_wdot) @ r + 2.0 * Sw @ (v - cd) + com_acc
    ang = R @ wdot_cb + Sw @ (wc - w) + base_wdot
    return lin, ang


def com_frame_state(model: RobotModel, surface: str) -> tuple[Array, Array, Array, Array]:
    """Eq. 5.1–5.4: the surface's (p, R_cb, ṗ, ω_cb) relative to the CoM, in base axes."""
    R, w = base_state(model)
    Rc, p = model.frame_pose(surface)
    v, wc = model.frame_velocity(surface)
    c, cd = model.com(), model.com_velocity()
    rel = p - c
    return R.T @ rel, R.T @ Rc, R.T @ (v - cd - cross(w, rel)), R.T @ (wc - w)


@dataclass(frozen=True, kw_only=True)
class ContactAccelerationConfig(FrameTaskConfig):
    weight: float = field(default=1.0e4, metadata=check(non_negative))
    stiffness: float = field(default=0.0, metadata=check(non_negative))  # [1/s^2] 0: pure acceleration task
    damping: float | None = field(default=0.0, metadata=check(non_negative))  # [1/s]


class ContactAccelerationTask(FrameTask):
    """6-D acceleration objective on a surface; targets set each tick by the balance state."""

    Config: ClassVar[type[TaskConfig]] = ContactAccelerationConfig
    placo_kind: ClassVar[str | None] = "frame"

    def __init__(self, name: str, config: ContactAccelerationConfig, model: RobotModel, ctl: Ctl = None) -> None:
        super().__init__(name, config, model, ctl)

    def set_world_acceleration(self, linear: Array, angular: Array) -> None:
        """World-frame target accelerations [m/s², rad/s²] of the surface frame."""
        self.target_acceleration[:3] = linear
        self.target_acceleration[3:] = angular
        self.invalidate()

    def set_com_frame_acceleration(self, pddot_b: Array, wdot_cb: Array, com_acc: Array, base_wdot: Array) -> None:
        """LQR output (CoM frame, base axes) → world target via eq. 5.5–5.6."""
        lin, ang = com_frame_to_world(self.model, self.frame, pddot_b, wdot_cb, com_acc, base_wdot)
        self.set_world_acceleration(lin, ang)

    def com_frame_state(self, model: RobotModel | None = None) -> tuple[Array, Array, Array, Array]:
        """This surface's (p, R_cb, ṗ, ω_cb) relative to the CoM, base axes (eq. 5.1–5.4), on the
        task's robot or on ``model`` (e.g. the observed robot)."""
        return com_frame_state(self.model if model is None else model, self.frame)

    def compute(self) -> None:
        # the pose targets are irrelevant with zero gains; keep them at the current pose
        self.target_rotation, self.target_position = self.model.frame_pose(self.frame)
        super().compute()


TASKS = {"contact_acceleration": ContactAccelerationTask}
