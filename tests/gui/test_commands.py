"""What the control process makes of the panel process's messages: posts on the controller, the
same kinds and logged data, a replaced element refused, a dragged gizmo's poses coalesced."""

from __future__ import annotations

import subprocess
import sys
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from fsm_balance.gui.commands import CommandDispatcher
from fsm_balance.gui.element_values import ElementReader
from fsm_balance.telemetry import Gui, NumberInput


class _Posts:
    def __init__(self) -> None:
        self.posted: list[tuple[str, Any, dict[str, Any]]] = []

    def __call__(self, kind: str, apply: Any, **data: Any) -> None:
        self.posted.append((kind, apply, data))


def _gain(values: list[float]) -> NumberInput:
    return NumberInput("Gain", lambda: 1.0, values.append)


def test_a_setter_reaches_the_element_the_panel_showed_or_its_owners_new_copy_not_another_control() -> None:
    gui, reader, posts, source = Gui(), ElementReader(), _Posts(), object()
    first: list[float] = []
    gui.add(source, ("Mine",), _gain(first))
    view = reader.read(gui).elements[0]
    dispatcher = CommandDispatcher(posts, lambda: reader)
    extra = {"category": view.category, "name": view.name, "token": view.token, "call": "setter", "value": 2.5}
    data = {"category": "Mine", "element": "Gain", "value": 2.5}
    dispatcher.dispatch("gui", data, extra)
    kind, apply, logged = posts.posted[-1]
    assert (kind, logged) == ("gui", data)
    ctl = SimpleNamespace(gui=gui)
    apply(ctl)
    assert first == [2.5]
    # the same source registers its folder again (a component at a reference capture): the panel's
    # widget, made for the first element, reaches the new one
    second: list[float] = []
    gui.remove(source)
    gui.add(source, ("Mine",), _gain(second))
    dispatcher.dispatch("gui", data, extra)
    posts.posted[-1][1](ctl)
    assert first == [2.5] and second == [2.5]
    # another source's control under the same name is a replacement: refused
    third: list[float] = []
    gui.remove(source)
    gui.add(object(), ("Mine",), _gain(third))
    dispatcher.dispatch("gui", data, extra)
    with pytest.raises(KeyError, match="was replaced"):
        posts.posted[-1][1](ctl)
    assert second == [2.5] and third == []


def test_a_dragged_gizmo_posts_once_per_tick_with_its_latest_pose() -> None:
    posts = _Posts()
    dispatcher = CommandDispatcher(posts, ElementReader)
    targets: list[np.ndarray] = []
    task = SimpleNamespace(name="Stand_com", set_target=lambda p: targets.append(np.array(p)))
    ctl = SimpleNamespace(solver=SimpleNamespace(tasks=[task]))
    data = {"task": "Stand_com", "target": "com"}
    for x in (0.1, 0.2, 0.3):
        dispatcher.dispatch("set_task_target", data, {"position": [x, 0.0, 0.8], "wxyz": [1.0, 0.0, 0.0, 0.0]})
    assert [(k, d) for k, _a, d in posts.posted] == [("set_task_target", data)]
    posts.posted[0][1](ctl)
    np.testing.assert_allclose(targets, [[0.3, 0.0, 0.8]])
    dispatcher.dispatch("set_task_target", data, {"position": [0.4, 0.0, 0.8], "wxyz": [1.0, 0.0, 0.0, 0.0]})
    assert len(posts.posted) == 2  # applied: the next pose is a new command


def test_the_control_side_does_not_import_viser() -> None:
    code = "import sys; import fsm_balance.gui.panel; print('viser' in sys.modules, 'mjviser' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True).stdout
    assert out.split() == ["False", "False"]


def test_in_order_makes_a_callback_viser_awaits_on_its_event_loop() -> None:
    """viser runs plain callbacks in a thread pool (in any order) and awaits coroutine functions in message order."""
    import asyncio
    import inspect

    from fsm_balance.gui.ordered import in_order

    seen: list[int] = []
    callback = in_order(lambda event: seen.append(event))
    assert inspect.iscoroutinefunction(callback)

    async def events() -> None:
        for i in range(5):
            await callback(i)

    asyncio.run(events())
    assert seen == [0, 1, 2, 3, 4]
