"""``posture``: joint-space PD towards target joint angles (thesis eq. 3.5–3.6).

Rows are the selected joints (default: every QP joint, pinocchio order); the Jacobian is the
selection [0 | I] of their velocity columns and J̇ v = 0. The target defaults to the robot's
posture when the task is created (mc_rtc's PostureTask); ``target`` overrides some joints.

YAML::

    type: posture
    weight: 1.0          # low: the posture only resolves redundancy
    stiffness: 10.0      # [1/s^2]
    target: {WAIST_P: 0.2}           # [rad], others keep the current posture (locked joints ignored)
    joints: [WAIST_P, WAIST_Y]       # optional selection of the rows
    jointWeights: {WAIST_P: 10.0}    # optional per-joint weight multipliers
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from fsm_balance.config.strict import key, ref, ref_keys
from fsm_balance.errors import ConfigError, UnknownNameError
from fsm_balance.fsm.api import Ctl
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import Array, Task, TaskConfig


@dataclass(frozen=True, kw_only=True)
class PostureConfig(TaskConfig):
    target: dict[str, float] = field(default_factory=dict, metadata=ref_keys("joint"))  # [rad] by joint name
    joints: list[str] | None = field(default=None, metadata=ref("joint"))
    joint_weights: dict[str, float] = field(default_factory=dict, metadata=key("jointWeights", **ref_keys("joint")))


class PostureTask(Task):
    """Joint-space posture task (rows: ``joints``)."""

    Config: ClassVar[type[TaskConfig]] = PostureConfig

    @classmethod
    def dimension(cls, config: TaskConfig) -> int | None:
        joints = getattr(config, "joints", None)
        return len(joints) if joints else None  # every QP joint: known with the robot only
    placo_kind: ClassVar[str | None] = "joints"

    def __init__(self, name: str, config: PostureConfig, model: RobotModel, ctl: Ctl = None) -> None:
        super().__init__(name, config, model, ctl)
        joints = list(config.joints) if config.joints is not None else list(model.joint_names)
        locked = set(model.module.config.locked_joints)
        for where, names in (("joints", joints), ("target", config.target), ("jointWeights", config.joint_weights)):
            for j in names:
                if j not in model.joint_names and not (where == "target" and j in locked):
                    raise UnknownNameError("joint", j, model.joint_names, path=where)
        if len(set(joints)) != len(joints):
            raise ConfigError(f"task '{name}': 'joints' lists a joint twice", path="joints")
        self.joints = joints
        self._row = {j: i for i, j in enumerate(joints)}
        self._vi = np.array([model.v_index(j) for j in joints], dtype=int)
        self._qi = np.array([model.q_index(j) for j in joints], dtype=int)
        self._init_dim_weight(len(joints))
        for j, w in config.joint_weights.items():
            if not w >= 0.0:
                raise ConfigError(f"task '{name}': joint weight of '{j}' must be >= 0", path="jointWeights")
            if j in joints:
                self._dim_weight[joints.index(j)] *= w
        self._jacobian = np.zeros((len(joints), model.nv))
        self._jacobian[np.arange(len(joints)), self._vi] = 1.0
        self._jdot_v = np.zeros(len(joints))
        self.target: Array = model.q[self._qi].copy()  # [rad]
        self.target_velocity: Array = np.zeros(len(joints))  # [rad/s]
        self.target_acceleration: Array = np.zeros(len(joints))  # [rad/s^2]
        self.set_target(config.target)

    def set_target(self, target: Mapping[str, float]) -> None:
        """Set target angles [rad] of some joints (others unchanged).

        Joints of the robot outside this task (locked out of the QP, or not selected) are
        ignored, so a whole stance such as ``module.half_sitting`` can be passed; names the
        robot does not have raise.
        """
        index = self._row
        for j, value in target.items():
            row = index.get(j)
            if row is not None:
                self.target[row] = float(value)
            elif j not in self.model.module.joints:
                raise UnknownNameError("joint", j, self.joints)
        self.invalidate()

    def reset(self) -> None:
        """Target = the current posture, zero velocity and acceleration."""
        self.target[:] = self.model.q[self._qi]
        self.target_velocity[:] = 0.0
        self.target_acceleration[:] = 0.0
        self.invalidate()

    def set_target_velocity(self, velocity: Array) -> None:
        self.target_velocity[:] = np.asarray(velocity, dtype=float)
        self.invalidate()

    def set_target_acceleration(self, acceleration: Array) -> None:
        self.target_acceleration[:] = np.asarray(acceleration, dtype=float)
        self.invalidate()

    def target_dict(self) -> dict[str, float]:
        return {j: float(t) for j, t in zip(self.joints, self.target, strict=True)}

    def placo_joints(self) -> list[str]:
        return self.joints

    def compute(self) -> None:
        self._error = self.target - self.model.q[self._qi]
        self._error_dot = self.target_velocity - self.model.v[self._vi]
        self._feedforward = self.target_acceleration


TASKS = {"posture": PostureTask}
