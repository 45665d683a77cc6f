"""Messages on the panel: the controller's ``ctl.messages`` (FSM ``Message`` states, failed panel
commands), every WARNING or ERROR logged under ``fsm_balance.*``, and the panel's own problem
(an invalid scenario edit under ``--watch``, shown until it is fixed).

Threads: :class:`MessageLog` lives in the control process; it is fed from the tick
(:class:`ControllerMessages`, a tick hook), from any thread that logs (:class:`PanelLogHandler`;
the panel process's records are logged again there) and from the runner
(:meth:`MessageLog.set_problem`); the panel's sender thread reads it through
:meth:`MessageLog.since` and sends what changed to the panel process's :class:`MessagesFolder`. The same (level, text) repeated
within :data:`REPEAT_WINDOW` from the same source is one entry with a count, so a flood stays
readable; from another source (the controller logs a failed panel command and puts it in
``ctl.messages``) it is the same message, shown once.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import viser

    from fsm_balance.fsm.host import FsmHost

KEEP = 200  # messages kept
SHOWN = 12  # messages listed in the folder, newest first
REPEAT_WINDOW = 2.0  # [s] wall: an identical message within it is counted, not added
HOST_LOGGER = "fsm_balance"  # ctl.message() logs here itself: its records are already in ctl.messages
ICON = {"error": "⛔", "warning": "⚠️", "success": "✅", "info": "ℹ️"}
COLOR = {"error": "red", "warning": "yellow", "success": "green", "info": "blue"}
NOTIFY_SECONDS = {"error": 10.0, "warning": 6.0, "success": 4.0, "info": 4.0}  # [s] a notification stays


@dataclass
class Entry:
    level: str  # info, success, warning, error
    text: str
    time: float | None  # [s] simulated, None outside the tick
    wall: float  # [s] monotonic, when it (last) arrived
    source: str = ""  # "controller", "log" or "panel"
    count: int = 1
    serial: int = 0  # bumped by each arrival (a repeat too)


class MessageLog:
    """The panel's messages, thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.entries: deque[Entry] = deque(maxlen=KEEP)
        self.problem: str | None = None  # shown above the list until cleared
        self.serial = 0  # bumped on every change

    def add(self, level: str, text: str, sim_time: float | None = None, source: str = "panel") -> None:
        level = level if level in ICON else "info"
        now = time.monotonic()
        with self._lock:
            self.serial += 1
            for e in reversed(self.entries):
                if now - e.wall > REPEAT_WINDOW:
                    break
                if e.level == level and e.text == text:
                    if e.source == source:
                        e.count, e.wall, e.serial = e.count + 1, now, self.serial
                    elif e.time is None:
                        e.time = sim_time
                    return
            self.entries.append(Entry(level, text, sim_time, now, source, serial=self.serial))

    def set_problem(self, text: str | None) -> None:
        with self._lock:
            if text != self.problem:
                self.problem = text
                self.serial += 1

    def since(self, serial: int) -> tuple[int, list[Entry], list[Entry], str | None]:
        """(serial now, entries newer than ``serial``, the newest :data:`SHOWN`, the problem)."""
        with self._lock:
            new = [Entry(**vars(e)) for e in self.entries if e.serial > serial]
            shown = [Entry(**vars(e)) for e in list(self.entries)[-SHOWN:]][::-1]
            return self.serial, new, shown, self.problem


class ControllerMessages:
    """Tick hook: copies the controller's new ``ctl.messages`` into the log."""

    def __init__(self, log: MessageLog) -> None:
        self.log = log
        self.index = 0

    def __call__(self, ctl: FsmHost) -> None:
        while self.index < len(ctl.messages):
            level, text = ctl.messages[self.index]
            self.log.add(str(level).lower(), str(text), ctl.time, source="controller")
            self.index += 1


class PanelLogHandler(logging.Handler):
    """WARNING and ERROR records of ``fsm_balance.*`` (not those ctl.message() already logged)."""

    def __init__(self, log: MessageLog) -> None:
        super().__init__(logging.WARNING)
        self.log = log

    def emit(self, record: logging.LogRecord) -> None:
        if record.name == HOST_LOGGER:
            return
        try:
            text = record.getMessage()
        except Exception:  # a bad format string must not break the logging call
            text = str(record.msg)
        self.log.add("error" if record.levelno >= logging.ERROR else "warning", text, source="log")


class MessagesFolder:
    """The problem (bold, red) and the newest messages; a notification per new message in every open tab.

    Fed (panel process) with what :meth:`MessageLog.since` returned in the control process."""

    def __init__(self, server: viser.ViserServer, gui: viser.GuiApi) -> None:
        self.server = server
        with gui.add_folder("Messages"):
            self.problem = gui.add_markdown("", visible=False)
            self.list = gui.add_markdown("*no messages*")
        self._notified: int | None = None  # messages before this folder's first update are listed, not notified

    def update(self, since: tuple[int, list[Entry], list[Entry], str | None]) -> None:
        serial, new, shown, problem = since
        if self._notified is None:
            self._notified, new = serial, []
        self.problem.content = "**⛔ " + _escape(problem).replace("\n", "  \n") + "**" if problem else ""
        self.problem.visible = bool(problem)
        self.list.content = "  \n".join(_line(e) for e in shown) or "*no messages*"
        for e in new:
            if e.serial > self._notified and e.count == 1:
                for client in self.server.get_clients().values():
                    client.add_notification(e.level.capitalize(), e.text, color=COLOR[e.level],
                                            auto_close_seconds=NOTIFY_SECONDS[e.level])
        self._notified = serial


def _line(e: Entry) -> str:
    stamp = f"t = {e.time:.2f} s · " if e.time is not None else ""
    repeat = f" (×{e.count})" if e.count > 1 else ""
    return f"{ICON[e.level]} {stamp}{_escape(e.text)}{repeat}"


def _escape(text: str) -> str:
    """Markdown-safe: a message's ``*``, ``_`` or backticks are shown as typed."""
    for ch in "\\`*_<>#|":
        text = text.replace(ch, "\\" + ch)
    return text
