"""``Message``: log a message (and show it on the panel), then output OK."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from fsm_balance.fsm.api import Ctl
from fsm_balance.fsm.state import State, StateConfig


@dataclass(frozen=True, kw_only=True)
class MessageConfig(StateConfig):
    message: str = ""
    log: Literal["info", "success", "warning", "error"] = "info"
    prefix: str = ""


class Message(State):
    """mc_rtc's Message state."""

    Config = MessageConfig

    def start(self, ctl: Ctl) -> None:
        prefix = self.config.prefix or self.name
        ctl.message(self.config.log, f"[{prefix}] {self.config.message}")

    def run(self, ctl: Ctl) -> bool:
        self.output("OK")
        return True


STATES = {"Message": Message}
