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


@pytest.mark.slow
def test_the_run_goes_on_when_its_panel_process_is_killed(panel_run) -> None:
    import psutil

    run = panel_run(duration=4.0, log=False)
    children = [p for p in psutil.Process(run.proc.pid).children() if "fsm_balance.gui.child" in " ".join(p.cmdline())]
    assert len(children) == 1, children
    children[0].kill()
    summary = run.finish(timeout=60.0)
    assert summary["status"] == "completed" and summary["sim_time"] == pytest.approx(4.0, abs=0.01)
    assert "panel process ended" in run.errors()
