"""``position``: the origin of a robot surface or body frame towards a world point (3 rows).

e = p* − p [m] (world axes, or the frame's axes with ``expressed_in: local``), J = the linear
rows of the frame's LOCAL_WORLD_ALIGNED Jacobian, J̇ v = the origin's classical acceleration
bias. The target defaults to the current position.

YAML (mc_rtc's PositionTask spellings)::

    type: position
    body: R_WRIST_Y_S            # or surface: RightHand
    position: [0.3, -0.2, 1.0]   # [m] world
    move: [0.0, 0.0, 0.05]       # or: displace the current position [m] (world)
    weight: 100.0
    stiffness: 30.0
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from fsm_balance.config.strict import Vec3
from fsm_balance.fsm.api import Ctl
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import Array, FrameTask, FrameTaskConfig, TaskConfig


@dataclass(frozen=True, kw_only=True)
class PositionConfig(FrameTaskConfig):
    position: Vec3 | None = None  # [m] world
    move: Vec3 | None = None  # [m] world offset from the current position

    def __check__(self) -> list[tuple[str, str]]:
        if self.position is not None and self.move is not None:
            return [("move", "give either 'position' or 'move', not both")]
        return super().__check__()


class PositionTask(FrameTask):
    """3D frame-origin position task."""

    Config: ClassVar[type[TaskConfig]] = PositionConfig
    placo_kind: ClassVar[str | None] = "position"
    rows: ClassVar[slice] = slice(0, 3)

    def __init__(self, name: str, config: PositionConfig, model: RobotModel, ctl: Ctl = None) -> None:
        super().__init__(name, config, model, ctl)
        if config.position is not None:
            self.set_target(config.position)
        elif config.move is not None:
            self.set_target(self.target_position + np.asarray(config.move))

    def set_target(self, position: Array) -> None:
        """World target [m]."""
        self.set_target_pose(position=position)


TASKS = {"position": PositionTask}
