"""The panel on a real controller driven from this process, viser in the panel process: its widgets
only send commands, the control process posts them, and the tick applies them."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from conftest import SCENARIO, live_panel
from ws_client import ViserWsClient


@pytest.fixture(scope="module")
def live() -> Iterator[tuple[Any, Any, ViserWsClient]]:
    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller

    ctl = Controller(load_scenario(SCENARIO, []))
    for _ in range(5):
        ctl.tick()
    with live_panel(ctl) as (panel, client):
        yield ctl, panel, client


def _drain(ctl: Any, client: ViserWsClient, kind: str, timeout: float = 10.0) -> None:
    """Wait until the panel's command reached the controller's queue."""
    t0 = time.monotonic()
    while not any(cmd.kind == kind for cmd in list(ctl.commands.queue)):
        assert time.monotonic() - t0 < timeout, f"no '{kind}' command posted"
        time.sleep(0.01)


def _tick_until(ctl: Any, condition: Any, timeout: float = 10.0) -> None:
    """Tick (as the loop would) until ``condition()``: the panel draws from the snapshots ticks take."""
    t0 = time.monotonic()
    while not condition():
        assert time.monotonic() - t0 < timeout, "condition not met"
        ctl.tick()
        time.sleep(0.005)


def test_push_is_posted_not_applied(live: tuple[Any, Any, ViserWsClient]) -> None:
    ctl, _panel, client = live
    before = len(ctl.pushes)
    client.set_value("Magnitude [N]", 150.0, "Number")
    client.set_value("Direction", "left", "Dropdown")
    client.click("Push")
    _drain(ctl, client, "push")
    assert len(ctl.pushes) == before  # the panel process never touches the controller
    ctl.tick()
    push = ctl.pushes[-1]
    assert push.source == "panel" and push.body == ctl.module.config.torso_body
    assert np.linalg.norm(push.force) == pytest.approx(150.0)
    assert push.force[1] > 140.0  # "left" in the robot's heading (it faces +x)
    assert any(e["kind"] == "panel" and e["command"] == "push" for e in ctl.events)


def test_task_weight_edit_goes_through_the_tick(live: tuple[Any, Any, ViserWsClient]) -> None:
    ctl, _panel, client = live
    client.find("Weight", "Number", within="FSM_posture")
    client.set_value("Weight", 7.5, "Number", within="FSM_posture")
    _drain(ctl, client, "set_task")
    assert ctl.posture_task.weight != 7.5
    ctl.tick()
    assert ctl.posture_task.weight == 7.5


def test_dragging_the_com_gizmo_moves_the_target(live: tuple[Any, Any, ViserWsClient]) -> None:
    ctl, _panel, client = live
    client.find("Target gizmo", "Checkbox", within="Stand_com")
    task = next(t for t in ctl.solver.tasks if t.name == "Stand_com")
    goal = task.target + np.array([0.02, -0.01, -0.03])
    name = "/targets/Stand_com"
    client.send({"type": "TransformControlsDragStartMessage", "name": name})
    client.send({"type": "TransformControlsUpdateMessage", "name": name, "wxyz": [1.0, 0.0, 0.0, 0.0], "position": goal.tolist()})
    client.send({"type": "TransformControlsDragEndMessage", "name": name})
    _drain(ctl, client, "set_task_target")
    assert not np.allclose(task.target, goal)  # posted, not applied: only a tick applies it
    # the queued command applies the latest pose the panel has sent by the tick it runs in; under
    # load the drag's update may come a tick later than the drag start's command
    _tick_until(ctl, lambda: bool(np.allclose(task.target, goal)))
    assert sum(cmd["command"] == "set_task_target" for cmd in ctl.events if cmd["kind"] == "panel") >= 1
    moved = goal + np.array([0.0, 0.03, 0.0])  # the drag has ended: the gizmo follows the target again
    task.set_target(moved)

    def shown(c: ViserWsClient) -> bool:
        node = c.scene.get(name)
        return node is not None and node["position"] is not None and bool(np.allclose(node["position"], moved, atol=1e-4))

    _tick_until(ctl, lambda: shown(client))


def test_next_state_and_force_transition_are_posted(live: tuple[Any, Any, ViserWsClient]) -> None:
    ctl, _panel, client = live
    assert client.wait_for(lambda c: c.entry("Next state", "Button")["props"].get("disabled") is False, 10.0)
    client.click("Next state")
    _drain(ctl, client, "next")
    assert ctl.executor.curr_state == "Stand"
    ctl.tick()
    ctl.tick()
    assert ctl.executor.curr_state == "Balance"
    client.set_value("Force transition", "Stand", "Dropdown")
    client.click("Force transition", within="FSM")
    _drain(ctl, client, "force_transition")
    ctl.tick()
    ctl.tick()
    assert ctl.executor.curr_state == "Stand"
    client.click("Interrupt")
    _drain(ctl, client, "interrupt")
    ctl.tick()
    ctl.tick()
    assert ctl.executor.state is None
    _tick_until(ctl, lambda: client.value("Current state", "Text") == "Stand (interrupted)")
    client.click("Force transition", within="FSM")
    _drain(ctl, client, "force_transition")
    ctl.tick()
    ctl.tick()
    assert ctl.executor.curr_state == "Stand" and ctl.executor.state is not None


def test_pause_and_reset_are_panel_flags(live: tuple[Any, Any, ViserWsClient]) -> None:
    _ctl, panel, client = live  # the flags are the control process's: the runner reads them between ticks
    client.click("Pause")
    assert client.wait_for(lambda c: c._match("Resume", "Button", None) is not None, 10.0)
    assert panel.paused
    client.click("Resume")
    assert client.wait_for(lambda c: c._match("Pause", "Button", None) is not None, 10.0)
    assert not panel.paused
    client.click("Reset")
    t0 = time.monotonic()
    while not panel.take_reset():
        assert time.monotonic() - t0 < 10.0, "Reset did not reach the panel"
        time.sleep(0.01)
    assert not panel.take_reset()  # once per press


class _Component:
    """A user's component with one element of every kind (no plugin state: registered directly)."""

    def __init__(self) -> None:
        self.enabled = False
        self.gain = 1.0
        self.offset = np.zeros(3)
        self.clicks = 0

    def elements(self) -> tuple[Any, ...]:
        from fsm_balance.telemetry import (
            ArrayInput,
            Arrow,
            Button,
            Checkbox,
            Label,
            NumberInput,
            Plot,
        )

        return (Label("status", lambda: f"clicked {self.clicks} times"),
                Checkbox("On", lambda: self.enabled, lambda v: setattr(self, "enabled", v)),
                NumberInput("Gain", lambda: self.gain, lambda v: setattr(self, "gain", v), min=0.0, max=5.0),
                ArrayInput("Offset", lambda: self.offset, lambda v: setattr(self, "offset", np.array(v))),
                Button("Click", lambda: setattr(self, "clicks", self.clicks + 1)),
                Plot("Gain plot", (("gain", lambda: self.gain),)),
                Arrow("push", lambda: np.zeros(3), lambda: np.array([0.0, 0.0, 100.0])))


def test_gui_elements_render_and_edits_go_through_the_tick(live: tuple[Any, Any, ViserWsClient]) -> None:
    ctl, _panel, client = live
    comp = _Component()
    ctl.gui.add(comp, ("Mine", "Inner"), *comp.elements())
    _tick_until(ctl, lambda: client._match("Gain", "Number", "Inner") is not None)
    assert client._inside(client.entry("Gain", "Number"), "Mine")  # nested folders
    client.find("Offset", "Vector3", within="Inner")
    client.find("On", "Checkbox", within="Inner")
    client.find("Click", "Button", within="Inner")
    assert client.wait_for(lambda c: any(e["type"] == "Uplot" and c._inside(e, "Inner") for e in c.gui.values()), 10.0)
    client.set_value("Gain", 2.5, "Number", within="Inner")
    client.set_value("On", True, "Checkbox", within="Inner")
    client.set_value("Offset", (0.1, 0.2, 0.3), "Vector3", within="Inner")
    client.click("Click", within="Inner")
    _drain(ctl, client, "gui")
    t0 = time.monotonic()
    while len(ctl.commands.queue) < 4:
        assert time.monotonic() - t0 < 10.0, "the edits were not all posted"
        time.sleep(0.01)
    assert comp.gain == 1.0 and comp.clicks == 0  # nothing applied outside the tick
    ctl.tick()
    assert comp.gain == 2.5 and comp.enabled and comp.clicks == 1
    np.testing.assert_allclose(comp.offset, [0.1, 0.2, 0.3])
    events = [e for e in ctl.events if e["kind"] == "panel" and e["command"] == "gui"]
    assert {e["element"] for e in events[-4:]} == {"Gain", "On", "Offset", "Click"}
    assert all(e["category"] == "Mine/Inner" for e in events[-4:])

    def shown(c: ViserWsClient) -> bool:
        return any(e["type"] == "Markdown" and e["props"].get("_markdown") == "clicked 1 times" for e in c.gui.values())

    _tick_until(ctl, lambda: shown(client))  # the getter's new value reaches the browser
    arrow = "/overlays/element_Mine_Inner_push"
    _tick_until(ctl, lambda: arrow in client.scene and client.scene[arrow]["visible"])
    comp.gain = 4.0  # the component changes its value by itself: the widget follows
    _tick_until(ctl, lambda: client.value("Gain", "Number", within="Inner") == 4.0)
    ctl.gui.remove(comp)
    _tick_until(ctl, lambda: client._match("Gain", "Number", None) is None and client._match("Mine", None, None) is None)
    _tick_until(ctl, lambda: not client.scene[arrow]["visible"])
