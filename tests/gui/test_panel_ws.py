"""``fsm-balance run`` with the panel, driven over viser's websocket protocol (no browser).

One StepByStep scenario (Stand → Balance): the test pushes the robot, presses "Next state",
tunes and recomputes the compliant balance gain in the folder the balance state registers in
``ctl.gui`` ("Compliant balance"), pauses and resumes, then checks the summary JSON and the .rrd
log. A second run presses "Reset" and checks the scenario restarted.
"""

from __future__ import annotations

import re
import socket
import time
from pathlib import Path

import pytest

from ws_client import ViserWsClient


def _markdown(client: ViserWsClient, pattern: str) -> str | None:
    """The content of the first markdown element matching ``pattern`` (regex)."""
    for e in client.gui.values():
        text = e["props"].get("_markdown")
        if e["type"] == "Markdown" and text and re.search(pattern, text):
            return str(text)
    return None


def _sim_time(client: ViserWsClient) -> float:
    status = _markdown(client, r"^t = ")
    assert status is not None, "no status line"
    return float(status.split()[2])


def _listening_addresses(port: int) -> set[str]:
    """Local addresses of the TCP sockets listening on ``port`` (Linux /proc/net/tcp[6])."""
    found = set()
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        path = Path(name)
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.rsplit(":", 1)
            if state == "0A" and int(hex_port, 16) == port:
                found.add(address)
    return found


def _external_address() -> str | None:
    """A non-loopback IPv4 address of this machine, if it has one."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("192.0.2.1", 9))  # TEST-NET-1: no packet is sent
            address = s.getsockname()[0]
    except OSError:
        return None
    return None if address.startswith("127.") else address


def _assert_loopback_only(port: int) -> None:
    addresses = _listening_addresses(port)
    if addresses:
        assert addresses == {"0100007F"}, f"listening on {addresses}, expected 127.0.0.1 only"
    external = _external_address()
    if external is not None:
        with pytest.raises(OSError):
            socket.create_connection((external, port), timeout=2.0).close()


@pytest.mark.slow
def test_push_next_state_balance_pause(panel_run) -> None:
    run = panel_run(duration=7.0)
    assert run.url.startswith("http://127.0.0.1:")
    _assert_loopback_only(run.port)
    with ViserWsClient(run.ws_url) as c:
        assert c.wait_for(lambda c: c.value("Current state", "Text") == "Stand"
                          and c.entry("Next state", "Button")["props"].get("disabled") is False, 30.0), "Stand never waited"
        c.set_value("Magnitude [N]", 60.0, "Number")
        c.click("Push")
        c.click("Next state")
        assert c.wait_for(lambda c: c.value("Current state", "Text") == "Balance", 30.0)
        c.find("Recompute gain", "Button", within="Compliant balance", timeout=30.0)
        # the state's status Label (a plugin element) says when the reference is captured
        assert c.wait_for(lambda c: _markdown(c, r"\*\*Balance\*\*: running") is not None, 30.0), "no balance reference"
        c.set_value("Q scale com", 2.0, "Number", within="Compliant balance")
        c.click("Recompute gain", within="Compliant balance")
        c.click("Pause")
        assert c.wait_for(lambda c: c._match("Resume", "Button", None) is not None, 10.0)
        time.sleep(0.6)
        t_paused = _sim_time(c)
        time.sleep(1.2)
        assert _sim_time(c) == pytest.approx(t_paused), "the simulation ran while paused"
        c.click("Resume")
        assert c.wait_for(lambda c: c._match("Pause", "Button", None) is not None, 10.0)
    s = run.finish(timeout=90.0)
    assert s["status"] == "completed" and not s["fell"]
    assert s["pushes"] >= 1 and [p["source"] for p in s["push_log"]] == ["panel"]
    assert s["push_log"][0]["force"][0] == pytest.approx(60.0, abs=1.0)
    assert s["states_visited"] == ["Stand", "Balance"]
    assert s["extra"]["balance"]["captures"] >= 2  # the reference capture, then Recompute gain
    assert s["timing"]["realtime_factor"] < 0.95  # the pause is wall time without simulated time

    from fsm_balance.log.reader import read_events

    pushes = [text for _t, _level, text in read_events(run.log, "/pushes")]
    assert any(text.startswith("push WAIST_R_S") and text.endswith("(panel)") for text in pushes), pushes
    events = [text for _t, _level, text in read_events(run.log, "/fsm/events")]
    assert "start Stand" in events and "start Balance" in events
    commands = [text for _t, _level, text in read_events(run.log, "/panel")]
    assert [text.split()[0] for text in commands[:2]] == ["push", "next"], commands
    assert "gui category=Compliant balance element=Q scale com value=2.0" in commands, commands
    assert "gui category=Compliant balance element=Recompute gain" in commands, commands


@pytest.mark.slow
def test_reset_restarts_the_scenario(panel_run) -> None:
    run = panel_run(duration=2.5, log=False)
    with ViserWsClient(run.ws_url) as c:
        assert c.wait_for(lambda c: c.entry("Next state", "Button")["props"].get("disabled") is False, 30.0)
        c.click("Push")
        c.click("Next state")
        assert c.wait_for(lambda c: c.value("Current state", "Text") == "Balance", 30.0)
        c.click("Reset")
        assert c.wait_for(lambda c: c.value("Current state", "Text") == "Stand", 30.0), "no restart"
    s = run.finish(timeout=60.0)
    assert s["status"] == "completed"
    assert s["pushes"] == 0 and s["states_visited"] == ["Stand"]  # the new run only
    assert s["sim_time"] == pytest.approx(2.5)
