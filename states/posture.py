"""``Posture``: move the controller's posture task to per-joint targets, complete on a criterion."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from fsm_balance.config.strict import check, non_negative, ref_keys
from fsm_balance.fsm.criteria import CompletionConfig, CompletionCriteria
from fsm_balance.fsm.state import State, StateConfig


@dataclass(frozen=True, kw_only=True)
class PostureConfig(StateConfig):
    target: dict[str, float] = field(default_factory=dict, metadata=ref_keys("joint"))  # [rad] joint -> angle
    stiffness: float | None = field(default=None, metadata=check(non_negative))  # [1/s^2] during the state
    completion: CompletionConfig | None = None  # on the posture task; None completes at once


class Posture(State):
    """Sets joint targets on the controller's posture task (the FSM's default posture task)."""

    Config = PostureConfig

    def start(self, ctl: Any) -> None:
        task = ctl.posture_task
        self._saved_stiffness = task.stiffness
        if self.config.stiffness is not None:
            task.set_stiffness(self.config.stiffness)
        task.set_target(dict(self.config.target))
        self._criteria = CompletionCriteria(self.config.completion, ctl.dt) if self.config.completion else None

    def run(self, ctl: Any) -> bool:
        if self._criteria is None:
            self.output("OK")
            return True
        self._criteria.tick()
        if self._criteria.completed(ctl.posture_task):
            self.output("OK")
            return True
        return False

    def teardown(self, ctl: Any) -> None:
        ctl.posture_task.set_stiffness(self._saved_stiffness)


STATES = {"Posture": Posture}
