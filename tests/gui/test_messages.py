"""Messages reach the panel over its websocket: an FSM ``Message`` state, a failed panel command
(once, though the controller both logs it and keeps it), a warning logged by the framework."""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from conftest import live_panel
from ws_client import ViserWsClient

SCENARIO = """\
robot: jvrc1
timestep: 0.005
simulation: {timestep: 0.001, control_mode: position}
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Hello:
    base: Message
    message: the robot says *hello*
    log: warning
  Stand: {base: HalfSitting}
init: Hello
transitions:
  - [Hello, OK, Stand]
"""


@pytest.fixture(scope="module")
def live(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Any, ViserWsClient]]:
    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller

    path = Path(tmp_path_factory.mktemp("messages")) / "hello.yaml"
    path.write_text(SCENARIO)
    ctl = Controller(load_scenario(path, []))
    with live_panel(ctl) as (panel, client):
        yield ctl, panel, client


def _messages(client: ViserWsClient) -> str:
    folder = client.find("Messages", "Folder")
    return "\n".join(str(e["props"].get("_markdown", "")) for e in client.gui.values()
                     if e["type"] == "Markdown" and e["container"] == folder)


def _tick_until(ctl: Any, client: ViserWsClient, text: str, timeout: float = 10.0) -> str:
    t0 = time.monotonic()
    while text not in (shown := _messages(client)):
        assert time.monotonic() - t0 < timeout, f"{text!r} never shown; Messages: {shown!r}"
        ctl.tick()
        time.sleep(0.01)
    return shown


def test_message_state_is_shown(live: tuple[Any, Any, ViserWsClient]) -> None:
    ctl, _panel, client = live
    shown = _tick_until(ctl, client, "[Hello] the robot says \\*hello\\*")  # markdown-escaped: shown as typed
    assert "⚠️" in shown and "t = " in shown


def test_failed_panel_command_is_shown_once(live: tuple[Any, Any, ViserWsClient]) -> None:
    ctl, panel, client = live

    def boom(_ctl: Any) -> None:
        raise ValueError("no such body")

    panel.post("push", boom)
    shown = _tick_until(ctl, client, "panel command push failed: no such body")
    assert shown.count("panel command push failed") == 1 and "×" not in shown, shown
    assert "⛔" in shown


def test_framework_warning_is_shown(live: tuple[Any, Any, ViserWsClient]) -> None:
    ctl, _panel, client = live
    logging.getLogger("fsm_balance.compliance.lqr").warning("gain %s is not stabilising", "K")
    _tick_until(ctl, client, "gain K is not stabilising")


def test_problem_is_shown_until_cleared(live: tuple[Any, Any, ViserWsClient]) -> None:
    ctl, panel, client = live
    panel.messages.set_problem("scenario.yaml:3: unknown key 'tymestep'")
    _tick_until(ctl, client, "unknown key 'tymestep'")
    panel.messages.set_problem(None)
    t0 = time.monotonic()
    while "tymestep" in _messages(client):
        assert time.monotonic() - t0 < 10.0, "the problem stayed after it was cleared"
        time.sleep(0.02)
