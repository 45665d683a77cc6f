"""The panel process's commands, applied to the controller: each one becomes ``ctl.post(kind, apply, **data)``.

The panel process's widgets send plain messages ``("command", kind, data, extra)``: ``data`` is
what the controller logs with the command (``ctl.events``: the same kinds and fields as a
scripted action), ``extra`` what applying it needs beyond that (a raw value, a gizmo pose, the
token of a ``ctl.gui`` element). :class:`CommandDispatcher` runs in the control process's
receiver thread and only posts: the next tick applies the command, ordered and logged.

Kinds: ``next``, ``interrupt``, ``force_transition`` (state), ``push`` (body, direction,
magnitude [N], duration [s], free), ``set_task`` (task and one of weight/stiffness/damping),
``set_task_target`` (task, target; the gizmo's latest pose: one command per tick at most while
it is dragged), ``gui`` (category, element, value: an element's setter or a Button's callback,
refused when another control replaced the element since the panel showed it; the same source
registering it again under the same name and type is not a replacement: :func:`current_element`).
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from fsm_balance.gui.element_values import ElementReader
from fsm_balance.gui.host import PanelError
from fsm_balance.telemetry import Element, Gui, Placed

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller

log = logging.getLogger("fsm_balance.gui")

Apply = Callable[["Controller"], None]


def push_force(q: np.ndarray, direction: str, magnitude: float, free: tuple[float, float, float]) -> np.ndarray:
    """World force [N]: the presets are in the robot's heading frame (base yaw), ``free`` is a world direction."""
    if direction == "free":
        d = np.asarray(free, dtype=float)
    else:
        x, y, z, w = (float(v) for v in q[3:7])
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        forward, left = np.array([math.cos(yaw), math.sin(yaw), 0.0]), np.array([-math.sin(yaw), math.cos(yaw), 0.0])
        d = {"forward": forward, "backward": -forward, "left": left, "right": -left}[direction]
    norm = float(np.linalg.norm(d))
    if not norm > 0.0 or not math.isfinite(norm):
        raise PanelError("push direction must be a non-zero vector")
    return magnitude * d / norm


def _task(ctl: Controller, name: str) -> Any:
    for t in ctl.solver.tasks:
        if t.name == name:
            return t
    raise KeyError(f"task '{name}' is no longer active")


def _push(data: dict[str, Any]) -> Apply:
    body, direction, duration = str(data["body"]), str(data["direction"]), float(data["duration"])
    magnitude, free = float(data["magnitude"]), tuple(float(v) for v in data["free"])

    def apply(c: Controller) -> None:
        c.push(body, push_force(c.observation.q, direction, magnitude, free), (0.0, 0.0, 0.0), duration, source="panel")  # type: ignore[arg-type]

    return apply


def _set_task(data: dict[str, Any]) -> Apply:
    name = str(data["task"])
    key = next(k for k in ("weight", "stiffness", "damping") if k in data)
    value = float(data[key])
    return lambda c: getattr(_task(c, name), f"set_{key}")(value)


def _set_target(task: Any, kind: str, position: np.ndarray, wxyz: np.ndarray) -> None:
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(wxyz, dtype=float))
    rotation = rotation.reshape(3, 3)
    if kind == "pose":
        task.set_target_pose(rotation, position)
    elif kind == "position":
        task.set_target_pose(position=position)
    elif kind == "orientation":
        task.set_target_pose(rotation=rotation)
    elif kind == "com":
        task.set_target(position)


class CommandDispatcher:
    """Turns the panel process's messages into posts on the current controller."""

    def __init__(self, post: Callable[..., None], reader: Callable[[], ElementReader]) -> None:
        self.post = post  # Panel.post: ctl.post on the current controller
        self.reader = reader  # the current Sampler's element reader
        self._lock = threading.Lock()
        self._targets: dict[str, tuple[str, np.ndarray, np.ndarray]] = {}  # task -> (kind, position [m], wxyz), not yet applied

    def dispatch(self, kind: str, data: dict[str, Any], extra: dict[str, Any]) -> None:
        if kind == "next":
            self.post(kind, lambda c: c.next_state(), **data)
        elif kind == "interrupt":
            self.post(kind, lambda c: c.interrupt(), **data)
        elif kind == "force_transition":
            state = str(data["state"])
            self.post(kind, lambda c: c.force_transition(state), **data)
        elif kind == "push":
            self.post(kind, _push(data), **data)
        elif kind == "set_task":
            self.post(kind, _set_task(data), **data)
        elif kind == "set_task_target":
            self._target(data, extra)
        elif kind == "gui":
            self.post(kind, self._element(extra), **data)
        else:
            log.warning("panel: unknown command %r ignored", kind)

    def reset(self) -> None:
        """A new controller: targets queued on the old one are dropped."""
        with self._lock:
            self._targets.clear()

    def _target(self, data: dict[str, Any], extra: dict[str, Any]) -> None:
        """The latest pose wins; one command is in the queue at a time per task."""
        name = str(data["task"])
        pose = (str(data["target"]), np.asarray(extra["position"], dtype=float), np.asarray(extra["wxyz"], dtype=float))
        with self._lock:
            queued = name in self._targets
            self._targets[name] = pose
        if queued:
            return

        def apply(c: Controller) -> None:
            with self._lock:
                target = self._targets.pop(name, None)
            if target is not None:
                _set_target(_task(c, name), *target)

        self.post("set_task_target", apply, **data)

    def _element(self, extra: dict[str, Any]) -> Apply:
        category, name, call = tuple(extra["category"]), str(extra["name"]), str(extra["call"])
        shown = self.reader().element(int(extra["token"]))
        args = (extra["value"],) if call == "setter" else ()

        def apply(c: Controller) -> None:
            getattr(current_element(c.gui, shown, category, name), call)(*args)

        return apply


def current_element(gui: Gui, shown: Placed | None, category: tuple[str, ...], name: str) -> Element:
    """The element a panel action on ``shown`` (the element its widget was made for) reaches now.

    The same element, or the one its own source registered again under the same category, name
    and type (a component re-registers its whole folder at every reference capture: a click on
    "Recompute gain" made a moment before must still recompute). Anything else was replaced by
    another control: KeyError, the action is refused."""
    current = next((p for p in gui.elements() if p.category == category and p.element.name == name), None)
    if shown is None or current is None:
        raise KeyError(f"GUI element '{'/'.join(category)}/{name}' was replaced")
    if current.element is shown.element:
        return current.element
    if current.source is shown.source and type(current.element) is type(shown.element):
        return current.element
    raise KeyError(f"GUI element '{'/'.join(category)}/{name}' was replaced")
