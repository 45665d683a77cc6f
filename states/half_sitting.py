"""``HalfSitting``: posture to the robot's half-sitting stance, CoM above the middle of the feet.

The controller's posture task gets the module's half-sitting targets (optionally a different
stiffness while the state runs); a CoM task holds the CoM above the midpoint of the module's
``feet`` surfaces at its current height. The state completes on ``completion`` (evaluated on
the posture task; mc_rtc's ``eval`` by default) and, as the last state of an FSM, keeps both
tasks alive until the run ends.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fsm_balance.config.strict import check, non_negative, positive
from fsm_balance.fsm.api import Ctl, placement_robot
from fsm_balance.fsm.criteria import CompletionConfig
from fsm_balance.fsm.posture import PostureStateConfig, PostureTargetState


@dataclass(frozen=True, kw_only=True)
class HalfSittingCoMConfig:
    weight: float = field(default=1000.0, metadata=check(non_negative))
    stiffness: float = field(default=20.0, metadata=check(non_negative))  # [1/s^2]
    height: float | None = field(default=None, metadata=check(positive))  # [m]; None keeps the current CoM height


@dataclass(frozen=True, kw_only=True)
class HalfSittingConfig(PostureStateConfig):
    com: HalfSittingCoMConfig | None = field(default_factory=HalfSittingCoMConfig)  # null: no CoM task
    completion: CompletionConfig | None = field(default_factory=lambda: CompletionConfig(eval=0.05))


class HalfSitting(PostureTargetState):
    """mc_rtc's HalfSitting, plus the CoM task a floating-base humanoid needs to stand."""

    Config = HalfSittingConfig

    def posture_target(self, ctl: Ctl) -> dict[str, float]:
        return ctl.robot.half_sitting_posture()  # mc_rtc stance, ankles levelled

    def start(self, ctl: Ctl) -> None:
        super().start(ctl)
        self.com_task = None
        if self.config.com is not None:
            feet = ctl.module.config.feet or list(ctl.module.surfaces)[:2]
            placed = placement_robot(ctl)
            mid = np.mean([placed.frame_pose(s)[1] for s in feet], axis=0)
            height = self.config.com.height if self.config.com.height is not None else float(ctl.robot.com()[2])
            target = np.array([mid[0], mid[1], height])
            self.com_task = self.add_task(
                ctl,
                ctl.new_task("com", f"{self.name}_com", {"weight": self.config.com.weight, "stiffness": self.config.com.stiffness, "target": target.tolist()}),
            )
            ctl.com_reference = target


STATES = {"HalfSitting": HalfSitting}
