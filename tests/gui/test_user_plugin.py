"""A user's own state plugin (a temp folder, loaded through ``StatesPaths``) logs a signal and
exposes a slider, with nothing under ``fsm_balance/`` knowing it: the slider appears in its
folder over the websocket, moving it changes the state's value, and the signal is in the .rrd."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from ws_client import ViserWsClient

PLUGIN = '''
from dataclasses import dataclass

from fsm_balance.fsm.state import State, StateConfig
from fsm_balance.telemetry import Label, NumberInput


@dataclass(frozen=True, kw_only=True)
class KnobConfig(StateConfig):
    gain: float = 1.0


class Knob(State):
    """Holds a gain the user tunes from the panel, and logs gain × elapsed time."""

    Config = KnobConfig

    def start(self, ctl):
        self.gain = self.config.gain
        self.elapsed = 0.0
        ctl.logger.add(self, "knob/gain", lambda: self.gain)
        ctl.logger.add(self, "knob/ramp", lambda: (self.gain * self.elapsed, self.elapsed), unit="s", labels=("value", "time"))
        ctl.gui.add(self, ("My knob", "Tuning"),
                    NumberInput("gain", lambda: self.gain, self.set_gain, min=0.0, max=10.0, step=0.1),
                    Label("shown", lambda: f"gain is {self.gain:.2f}"))

    def set_gain(self, value):
        self.gain = float(value)

    def run(self, ctl):
        self.elapsed += ctl.dt
        return False


STATES = {"Knob": Knob}
'''

SCENARIO = '''
robot: jvrc1
timestep: 0.005
simulation: {timestep: 0.001, control_mode: position}
StatesPaths: [my_states]
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Tune: {base: Knob, gain: 1.5}
init: Tune
transitions: []
log: {rate: null}  # the plugin's entries at every tick (the checks below compare ticks; by default 25 Hz)
'''


@pytest.fixture
def user_scenario(tmp_path: Path) -> Path:
    folder = tmp_path / "my_states"
    folder.mkdir()
    (folder / "knob.py").write_text(textwrap.dedent(PLUGIN))
    path = tmp_path / "knob.yaml"
    path.write_text(SCENARIO)
    return path


def _markdown_in(client: ViserWsClient, folder: str) -> str | None:
    for e in client.gui.values():
        if e["type"] == "Markdown" and client._inside(e, folder):
            return str(e["props"].get("_markdown"))
    return None


@pytest.mark.slow
def test_user_plugin_slider_and_log(panel_run, user_scenario: Path) -> None:
    from fsm_balance.log.reader import RunLog

    run = panel_run(duration=3.0, scenario=user_scenario)
    with ViserWsClient(run.ws_url) as c:
        c.find("gain", "Number", within="Tuning", timeout=30.0)
        assert c._inside(c.entry("gain", "Number"), "My knob")  # nested: My knob / Tuning
        assert c.wait_for(lambda c: c.value("gain", "Number", within="Tuning") == pytest.approx(1.5), 10.0)
        c.set_value("gain", 4.0, "Number", within="Tuning")
        assert c.wait_for(lambda c: _markdown_in(c, "Tuning") == "gain is 4.00", 20.0), _markdown_in(c, "Tuning")
    s = run.finish(timeout=60.0)
    assert s["status"] == "completed" and not s["fell"]
    log = RunLog(run.log)
    t, gain = log.scalars("/knob/gain")
    assert gain[0] == 1.5 and gain[-1] == 4.0 and set(np.unique(gain)) == {1.5, 4.0}
    t_change = t[np.argmax(gain == 4.0)]
    panel = [(te, text) for te, _l, text in log.events("/panel")]
    assert [text for _te, text in panel] == ["gui category=My knob/Tuning element=gain value=4.0"]
    assert t_change == pytest.approx(panel[0][0])  # applied by the tick that drained the command
    t_ramp, value = log.scalars("/knob/ramp/value")
    _t, elapsed = log.scalars("/knob/ramp/time")
    np.testing.assert_allclose(value, np.interp(t_ramp, t, gain) * elapsed)
    assert len(t_ramp) == len(t) == round(3.0 / 0.005)
