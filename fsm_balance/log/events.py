"""The run log's text entries: FSM states and events, pushes, panel actions, ``ctl.message()``.

Entities: ``/fsm/state`` (one entry per state start, nested states as ``Meta/Sub``),
``/fsm/events`` (every FSM event), ``/pushes`` (one WARN entry per push), ``/panel`` (every
panel command) and ``/messages``. An event is stamped with its own time (the tick that emitted
it); a message with the time of the tick that logged it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr

from fsm_balance.log.entries import SIM_TIME, TICK

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller

LEVELS = {"debug": rr.TextLogLevel.DEBUG, "info": rr.TextLogLevel.INFO, "success": rr.TextLogLevel.INFO,
          "warning": rr.TextLogLevel.WARN, "warn": rr.TextLogLevel.WARN, "error": rr.TextLogLevel.ERROR,
          "critical": rr.TextLogLevel.CRITICAL}


class TextLog:
    """Follows ``ctl.events`` and ``ctl.messages`` of the controller being recorded."""

    def __init__(self, rec: rr.RecordingStream) -> None:
        self.rec = rec
        self.event_index = 0
        self.message_index = 0
        self.t_offset = 0.0  # [s] sim_time of the current controller's t = 0

    def restart(self, t_offset: float) -> None:
        """A new controller (the panel's Reset): its events and clock start again."""
        self.event_index = 0
        self.message_index = 0
        self.t_offset = t_offset

    def text(self, path: str, t: float, tick: int, text: str, level: str) -> None:
        self.rec.set_time(SIM_TIME, duration=t)
        self.rec.set_time(TICK, sequence=max(tick, 0))
        self.rec.log(path, rr.TextLog(text, level=level))

    def update(self, ctl: Controller, t: float, tick: int) -> None:
        """The events and messages since the last tick (messages at ``t``)."""
        events = ctl.events
        while self.event_index < len(events):
            self._event(ctl, events[self.event_index], tick)
            self.event_index += 1
        messages = ctl.messages
        while self.message_index < len(messages):
            level, text = messages[self.message_index]
            self.text("/messages", t, tick, str(text), LEVELS.get(str(level).lower(), rr.TextLogLevel.INFO))
            self.message_index += 1

    def _event(self, ctl: Controller, e: dict[str, Any], tick: int) -> None:
        kind = str(e.get("kind", "event"))
        t = self.t_offset + float(e.get("time", ctl.time))
        info = rr.TextLogLevel.INFO
        if kind in ("start", "completed", "finished", "teardown", "interrupted"):
            state = str(e.get("state"))
            fsm = e.get("fsm")
            name = state if fsm in (None, ctl.executor.name) else f"{fsm}/{state}"
            if kind == "start":
                self.text("/fsm/state", t, tick, name, info)
            output = f" → {e['output']}" if e.get("output") is not None else ""
            self.text("/fsm/events", t, tick, f"{kind} {name}{output}", info)
        elif kind in ("add_contact", "remove_contact"):
            verb = "add" if kind == "add_contact" else "remove"
            self.text("/fsm/events", t, tick, f"{verb} contact {e.get('robot_surface')}/{e.get('env_surface')}", info)
        elif kind == "push":
            force = np.asarray(e.get("force", (0.0, 0.0, 0.0)), dtype=float)
            duration = float(e.get("duration", 0.0))
            torque = np.asarray(e.get("torque", (0.0, 0.0, 0.0)), dtype=float)
            text = (f"push {e.get('body')}: force {_vec(force)} N, torque {_vec(torque)} N.m, "
                    f"{duration:.3f} s ({e.get('source', '?')})")
            self.text("/pushes", t, tick, text, rr.TextLogLevel.WARN)
        elif kind == "panel":
            rest = _kv({k: v for k, v in e.items() if k not in ("time", "kind", "command")})
            self.text("/panel", t, tick, f"{e.get('command')}{' ' + rest if rest else ''}", info)
        else:
            rest = _kv({k: v for k, v in e.items() if k not in ("time", "kind")})
            self.text("/fsm/events", t, tick, f"{kind}{' ' + rest if rest else ''}", info)


def _vec(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def _kv(data: dict[str, Any]) -> str:
    return " ".join(f"{k}={v}" for k, v in data.items())
