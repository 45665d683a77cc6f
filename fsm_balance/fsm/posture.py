"""A base for states that drive the FSM's posture task (mc_rtc's Posture and HalfSitting).

While the state runs the controller's posture task gets the state's targets (and optionally
another stiffness, restored at teardown); the state completes on its ``completion`` criterion
evaluated on the posture task, or at once without one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fsm_balance.config.strict import check, non_negative
from fsm_balance.fsm.api import Ctl
from fsm_balance.fsm.criteria import CompletionConfig, CompletionCriteria
from fsm_balance.fsm.state import State, StateConfig


@dataclass(frozen=True, kw_only=True)
class PostureStateConfig(StateConfig):
    stiffness: float | None = field(default=None, metadata=check(non_negative))  # [1/s^2] while the state runs
    completion: CompletionConfig | None = None  # on the posture task; None completes at once


class PostureTargetState(State):
    """Subclasses give :meth:`posture_target`; this class handles stiffness and completion."""

    Config = PostureStateConfig

    def posture_target(self, ctl: Ctl) -> dict[str, float]:
        """Joint targets [rad] by name."""
        raise NotImplementedError

    def start(self, ctl: Ctl) -> None:
        task = ctl.posture_task
        self._saved_stiffness = task.stiffness
        if self.config.stiffness is not None:
            task.set_stiffness(self.config.stiffness)
        task.set_target(self.posture_target(ctl))
        self._criteria = CompletionCriteria(self.config.completion, ctl.dt) if self.config.completion else None

    def run(self, ctl: Ctl) -> bool:
        if self._criteria is not None:
            self._criteria.tick()
            if not self._criteria.completed(ctl.posture_task):
                return False
        self.output("OK")
        return True

    def teardown(self, ctl: Ctl) -> None:
        ctl.posture_task.set_stiffness(self._saved_stiffness)
