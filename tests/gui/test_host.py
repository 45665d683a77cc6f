"""The panel listens on loopback unless --host says otherwise, and then it warns."""

from __future__ import annotations

import re
import socket
import subprocess
import sys

import pytest

from conftest import ROOT, SCENARIO
from fsm_balance.gui.host import DEFAULT_HOST, PanelError, check_bind, is_loopback, resolve_host


def test_default_is_loopback(capsys: pytest.CaptureFixture[str]) -> None:
    assert resolve_host(None) == DEFAULT_HOST == "127.0.0.1"
    assert resolve_host("localhost") == "localhost" and resolve_host("::1") == "::1"
    assert "WARNING" not in capsys.readouterr().err
    check_bind("127.0.0.1")
    check_bind("localhost")


def test_non_loopback_needs_the_explicit_host(capsys: pytest.CaptureFixture[str]) -> None:
    assert not is_loopback("0.0.0.0") and not is_loopback("192.0.2.7") and not is_loopback("")
    with pytest.raises(PanelError, match="without an explicit --host"):
        check_bind("192.0.2.8")
    from fsm_balance.gui.panel import Panel

    with pytest.raises(PanelError):
        Panel(object(), host="0.0.0.0", port=0)  # refused before it touches the controller or binds
    assert resolve_host("192.0.2.8") == "192.0.2.8"
    assert "WARNING" in capsys.readouterr().err
    check_bind("192.0.2.8")  # allowed now: the user typed it
    with pytest.raises(PanelError):
        resolve_host("  ")


def test_warning_message_text(capsys: pytest.CaptureFixture[str]) -> None:
    resolve_host("192.0.2.9")
    err = capsys.readouterr().err
    assert err.startswith("WARNING") and "with the panel's token" in err and "can move the robot" in err


@pytest.mark.slow
def test_cli_host_warns_and_binds_all(panel_run) -> None:
    run = panel_run("--host", "0.0.0.0", duration=0.5, log=False)
    assert re.fullmatch(r"http://0\.0\.0\.0:\d+/\?token=[\w-]{40,}", run.url), run.url  # a non-loopback panel has a token
    s = run.finish(timeout=60.0)
    assert s["status"] == "completed"
    err = run.errors()
    assert "WARNING: the panel listens on 0.0.0.0" in err and "can move the robot" in err


@pytest.mark.slow
def test_port_in_use_is_an_error_not_another_port(tmp_path) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = subprocess.run([sys.executable, "-m", "fsm_balance.cli", "run", str(SCENARIO), "--port", str(port),
                               "--duration", "0.5", "--no-log"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert f"port {port} is in use" in proc.stderr


@pytest.mark.slow
def test_cli_insecure_host_has_no_token(panel_run) -> None:
    run = panel_run("--host", "0.0.0.0", "--insecure", duration=0.5, log=False)
    assert re.fullmatch(r"http://0\.0\.0\.0:\d+", run.url), run.url
    assert run.finish(timeout=60.0)["status"] == "completed"
    assert "--insecure: the panel on 0.0.0.0 has no token" in run.errors()
