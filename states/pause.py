"""``Pause``: wait ``duration`` seconds, then output OK."""

from __future__ import annotations

from dataclasses import dataclass, field

from fsm_balance.config.strict import check, non_negative
from fsm_balance.fsm.api import Ctl
from fsm_balance.fsm.state import State, StateConfig


@dataclass(frozen=True, kw_only=True)
class PauseConfig(StateConfig):
    duration: float = field(default=0.0, metadata=check(non_negative))  # [s]


class Pause(State):
    """mc_rtc's Pause state."""

    Config = PauseConfig

    def start(self, ctl: Ctl) -> None:
        self.elapsed = 0.0  # [s]

    def run(self, ctl: Ctl) -> bool:
        self.elapsed += ctl.dt
        if self.elapsed >= self.config.duration - 1e-9:
            self.output("OK")
            return True
        return False


STATES = {"Pause": Pause}
