"""The panel process can die without taking the control loop with it."""

from __future__ import annotations

import logging
import os
import signal
import time

import pytest
from conftest import SCENARIO


def test_a_killed_panel_process_does_not_stop_the_loop(caplog: pytest.LogCaptureFixture) -> None:
    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller
    from fsm_balance.gui.panel import Panel

    ctl = Controller(load_scenario(SCENARIO, []))
    panel = Panel(ctl, port=0)
    panel.start()
    try:
        for _ in range(20):
            ctl.tick()
        process = panel.process.process
        assert process is not None
        os.kill(process.pid, signal.SIGKILL)
        t0 = time.monotonic()
        with caplog.at_level(logging.ERROR, logger="fsm_balance.gui"):
            while panel.process.alive:  # the loop goes on while the pipe ends
                assert time.monotonic() - t0 < 20.0, "the panel process's end was not noticed"
                ctl.tick()
            ticks = ctl.ticks
            for _ in range(50):
                ctl.tick()
        assert ctl.ticks == ticks + 50
        assert any("panel process ended" in r.getMessage() for r in caplog.records)
        panel.attach(Controller(load_scenario(SCENARIO, [])))  # a Reset after the panel died does not wait for it
        panel.ctl.tick()
        panel.set_paused(True)
        assert panel.paused
    finally:
        t0 = time.monotonic()
        panel.stop()
        assert time.monotonic() - t0 < 10.0
