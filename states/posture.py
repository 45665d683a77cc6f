"""``Posture``: move the controller's posture task to per-joint targets, complete on a criterion."""

from __future__ import annotations

from dataclasses import dataclass, field

from fsm_balance.config.strict import ref_keys
from fsm_balance.fsm.api import Ctl
from fsm_balance.fsm.posture import PostureStateConfig, PostureTargetState


@dataclass(frozen=True, kw_only=True)
class PostureConfig(PostureStateConfig):
    target: dict[str, float] = field(default_factory=dict, metadata=ref_keys("joint"))  # [rad] joint -> angle


class Posture(PostureTargetState):
    """Sets joint targets on the controller's posture task (the FSM's default posture task)."""

    Config = PostureConfig

    def posture_target(self, ctl: Ctl) -> dict[str, float]:
        return dict(self.config.target)


STATES = {"Posture": Posture}
