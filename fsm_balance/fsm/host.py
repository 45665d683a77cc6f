"""What an FSM needs from its controller, as a base class the real controller extends.

Tests drive the FSM on a light subclass (no robot, no simulator); the real
:class:`fsm_balance.control.controller.Controller` adds the robot, solver and simulator.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any

from fsm_balance.fsm.executor import Executor
from fsm_balance.telemetry import Gui, Logger

if TYPE_CHECKING:
    from fsm_balance.balance.component import BalanceComponent

log = logging.getLogger("fsm_balance")


class FsmHost:
    """The FSM-facing part of a controller: time step, events, executors, messages."""

    def __init__(self, dt: float) -> None:
        self.dt = dt  # [s] control period
        self.time = 0.0  # [s]
        self.events: list[dict[str, Any]] = []  # every FSM event, in order (the log reads them)
        self.executors: list[Executor] = []  # main first, then nested (Meta) ones
        self.messages: list[tuple[str, str]] = []
        self.logger = Logger()  # log entries by source (states, tasks, components add and remove their own)
        self.gui = Gui()  # panel elements by source and category
        self.balance: BalanceComponent | None = None  # the persistent balance (the controller sets it from the scenario)

    def fsm_event(self, kind: str, data: dict[str, Any]) -> None:
        self.events.append({"time": self.time, "kind": kind, **data})

    def register_executor(self, executor: Executor) -> None:
        self.executors.append(executor)

    def unregister_executor(self, executor: Executor) -> None:
        if executor in self.executors:
            self.executors.remove(executor)

    def message(self, level: str, text: str) -> None:
        self.messages.append((level, text))
        getattr(log, "info" if level == "success" else level, log.info)(text)

    def reset_postures(self) -> None:
        """mc_rtc resets the posture task to the current posture between states; override it."""

    def states_visited(self) -> list[str]:
        return [e["state"] for e in self.events if e["kind"] == "start"]
