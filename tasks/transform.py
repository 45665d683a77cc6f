"""``transform``: a robot surface or body frame towards a world pose (6 rows).

Rows (position, orientation): e = (p* − p, log3(R* Rᵀ)) [m, rad] in world axes, or in the
frame's own axes with ``expressed_in: local`` (see :class:`fsm_balance.solver.task.FrameTask`);
J is the frame's 6D Jacobian (LOCAL_WORLD_ALIGNED), J̇ v its classical acceleration bias.
The target defaults to the frame's pose when the task is created.

YAML (mc_rtc's TransformTask spellings)::

    type: transform
    surface: LeftHand            # or body: L_WRIST_Y_S
    weight: 1000.0
    stiffness: 50.0
    target: {translation: [0.3, 0.2, 1.0], rotation: [0.0, 1.57, 0.0]}  # [m], rpy [rad]
    move: {translation: [0, 0, 0.05]}   # or: displace the current pose (world offset, rotation pre-multiplied)
    dimWeight: [1, 1, 1, 1, 1, 1]
    expressed_in: world          # world | local: axes of the rows and of dimWeight
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from fsm_balance.fsm.api import Ctl
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import FrameTask, FrameTaskConfig, PoseConfig, TaskConfig


@dataclass(frozen=True, kw_only=True)
class TransformConfig(FrameTaskConfig):
    target: PoseConfig | None = None  # world pose
    move: PoseConfig | None = None  # displacement of the current pose (world)

    def __check__(self) -> list[tuple[str, str]]:
        if self.target is not None and self.move is not None:
            return [("move", "give either 'target' or 'move', not both")]
        return super().__check__()


class TransformTask(FrameTask):
    """6D frame pose task."""

    Config: ClassVar[type[TaskConfig]] = TransformConfig
    placo_kind: ClassVar[str | None] = "frame"
    rows: ClassVar[slice] = slice(0, 6)

    def __init__(self, name: str, config: TransformConfig, model: RobotModel, ctl: Ctl = None) -> None:
        super().__init__(name, config, model, ctl)
        if config.target is not None:
            self.set_target_pose(config.target.matrix(), config.target.translation)
        elif config.move is not None:
            self.set_target_pose(
                config.move.matrix() @ self.target_rotation, self.target_position + config.move.translation
            )


TASKS = {"transform": TransformTask}
