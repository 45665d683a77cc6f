"""``orientation``: the orientation of a robot surface or body frame towards a world target (3 rows).

e = log3(R* Rᵀ) [rad], the rotation vector (world axes, or the frame's axes with
``expressed_in: local``) turning the current orientation into the target; J = the angular rows of
the frame Jacobian, J̇ v = the angular acceleration bias. The target defaults to the current one.

YAML (mc_rtc's OrientationTask spellings)::

    type: orientation
    body: WAIST_R_S              # or surface: LeftFoot
    orientation: [0.0, 0.0, 0.0] # roll, pitch, yaw [rad] (R = Rz Ry Rx)
    weight: 10.0
    stiffness: 20.0
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from fsm_balance.config.strict import Vec3
from fsm_balance.fsm.api import Ctl
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import (
    Array,
    FrameTask,
    FrameTaskConfig,
    TaskConfig,
    rpy_to_matrix,
)


@dataclass(frozen=True, kw_only=True)
class OrientationConfig(FrameTaskConfig):
    orientation: Vec3 | None = None  # roll, pitch, yaw [rad], world


class OrientationTask(FrameTask):
    """3D frame orientation task."""

    Config: ClassVar[type[TaskConfig]] = OrientationConfig
    placo_kind: ClassVar[str | None] = "orientation"
    rows: ClassVar[slice] = slice(3, 6)

    def __init__(self, name: str, config: OrientationConfig, model: RobotModel, ctl: Ctl = None) -> None:
        super().__init__(name, config, model, ctl)
        if config.orientation is not None:
            self.set_target(rpy_to_matrix(config.orientation))

    def set_target(self, rotation: Array) -> None:
        """World target rotation (3, 3)."""
        self.set_target_pose(rotation=rotation)


TASKS = {"orientation": OrientationTask}
