"""``fsm-balance run CONFIG --watch`` over the panel's websocket: an edit of a state's parameter
and of a state's name on disk restarts the run and the open client follows (Messages, the FSM
folder's states); a broken file leaves the run going and shows the error with its file:line
until it is fixed; an edit of a plugin state (``StatesPaths``) reloads too."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ws_client import ViserWsClient

SCENARIO = """\
robot: jvrc1
timestep: 0.005
StatesPaths: [plugins]
simulation: {{timestep: 0.001, control_mode: position}}
contacts:
  - {{robot_surface: LeftFoot, env_surface: floor}}
  - {{robot_surface: RightFoot, env_surface: floor}}
states:
  Hello:
    base: Message
    message: {message}
  {stand}: {{base: HalfSitting}}
  Hi: {{base: Greet}}
init: Hi
transitions:
  - [Hi, OK, Hello]
  - [Hello, OK, {stand}]
"""

PLUGIN = '''\
from fsm_balance.fsm.state import State


class Greet(State):
    def start(self, ctl):
        ctl.message("info", "greeting {word}")

    def run(self, ctl):
        self.output("OK")
        return True


STATES = {{"Greet": Greet}}
'''


def _messages(c: ViserWsClient) -> str:
    folder = c._match("Messages", "Folder", None)
    return "\n".join(str(e["props"].get("_markdown", "")) for e in c.gui.values()
                     if e["type"] == "Markdown" and folder is not None and e["container"] == folder)


def _sim_time(c: ViserWsClient) -> float:
    for e in c.gui.values():
        text = str(e["props"].get("_markdown", ""))
        if e["type"] == "Markdown" and text.startswith("t = "):
            return float(text.split()[2])
    return -1.0


def _options(c: ViserWsClient) -> list[str]:
    uuid = c._match("Force transition", "Dropdown", "FSM")
    return list(c.gui[uuid]["props"].get("options", ())) if uuid else []


def _write(path: Path, text: str) -> None:
    tmp = path.with_suffix(".tmp")  # as editors do: a new file renamed over the old one
    tmp.write_text(text)
    tmp.replace(path)


@pytest.mark.slow
def test_watch_reload_error_and_fix(panel_run, tmp_path: Path) -> None:
    scenario = tmp_path / "hello.yaml"
    (tmp_path / "plugins").mkdir()
    plugin = tmp_path / "plugins" / "greet.py"
    plugin.write_text(PLUGIN.format(word="one"))
    scenario.write_text(SCENARIO.format(message="version one", stand="Stand"))
    run = panel_run("--watch", duration=600.0, log=False, scenario=scenario)
    with ViserWsClient(run.ws_url) as c:
        assert c.wait_for(lambda c: "[Hello] version one" in _messages(c) and "greeting one" in _messages(c)
                          and c.value("Current state", "Text") == "Stand", 60.0), _messages(c)
        assert "Stand" in _options(c) and "Standstill" not in _options(c)

        _write(scenario, SCENARIO.format(message="version two", stand="Standstill"))  # a parameter and a state name
        assert c.wait_for(lambda c: "[Hello] version two" in _messages(c) and "Standstill" in _options(c)
                          and c.value("Current state", "Text") == "Standstill", 60.0), (_messages(c), _options(c))
        assert "Stand" not in _options(c)  # the FSM folder was rebuilt for the new scenario
        assert "reloaded hello.yaml" in _messages(c)

        broken = SCENARIO.format(message="version three", stand="Standstill").replace("timestep: 0.005", "tymestep: 0.005")
        _write(scenario, broken)
        assert c.wait_for(lambda c: "tymestep" in _messages(c), 60.0), _messages(c)
        problem = _messages(c)
        assert re.search(r"hello\.yaml:2\b", problem.replace("\\", "")), problem  # the offending key's file:line
        t_broken = _sim_time(c)
        assert c.wait_for(lambda c: _sim_time(c) > t_broken + 0.5, 30.0), "the run stopped on an invalid edit"
        assert c.value("Current state", "Text") == "Standstill" and "version three" not in _messages(c)

        _write(scenario, SCENARIO.format(message="version three", stand="Standstill"))
        assert c.wait_for(lambda c: "tymestep" not in _messages(c) and "[Hello] version three" in _messages(c), 60.0), _messages(c)

        _write(plugin, PLUGIN.format(word="two"))  # a plugin file of StatesPaths
        assert c.wait_for(lambda c: "greeting two" in _messages(c), 60.0), _messages(c)
    err = run.errors()
    assert "reload failed (the run goes on)" in err and "Traceback" not in err, err
    assert run.finish(timeout=60.0, terminate=True)["status"] == "stopped by SIGTERM"
