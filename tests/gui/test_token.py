"""A panel with a token (what a non-loopback ``--host`` gets): without the token a client cannot
open the page nor the websocket, so it cannot press a button; with it, it can."""

from __future__ import annotations

import http.client
import time
from collections.abc import Iterator
from typing import Any

import pytest
from websockets.exceptions import InvalidStatus

from conftest import SCENARIO
from ws_client import ViserWsClient

TOKEN = "test-token-0123456789"


@pytest.fixture(scope="module")
def panel() -> Iterator[Any]:
    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller
    from fsm_balance.gui.panel import Panel

    panel = Panel(Controller(load_scenario(SCENARIO, [])), port=0, token=TOKEN)
    panel.start()
    try:
        yield panel
    finally:
        panel.stop()


def _get(port: int, path: str, cookie: str | None = None) -> http.client.HTTPResponse:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10.0)
    conn.request("GET", path, headers={"Cookie": cookie} if cookie else {})
    response = conn.getresponse()
    response.read()
    conn.close()
    return response


def test_url_carries_the_token(panel: Any) -> None:
    assert panel.url == f"http://127.0.0.1:{panel.port}/?token={TOKEN}"
    assert panel.viser_port is not None and panel.viser_port != panel.port  # viser itself is behind the proxy


def test_websocket_without_or_with_a_wrong_token_is_refused(panel: Any) -> None:
    for url in (f"ws://127.0.0.1:{panel.port}/", f"ws://127.0.0.1:{panel.port}/?token=nope"):
        with pytest.raises(InvalidStatus) as info:
            ViserWsClient(url, timeout=5.0)
        assert info.value.response.status_code == 403
    assert not panel.paused


def test_websocket_with_the_token_presses_a_button(panel: Any) -> None:
    with ViserWsClient(f"ws://127.0.0.1:{panel.port}/?token={TOKEN}") as client:
        client.click("Pause", within="FSM")
        t0 = time.monotonic()
        while not panel.paused:
            assert time.monotonic() - t0 < 10.0, "Pause pressed with the token had no effect"
            time.sleep(0.02)
    panel.set_paused(False)


def test_page_token_becomes_a_cookie(panel: Any) -> None:
    assert _get(panel.port, "/").status == 403
    first = _get(panel.port, f"/?token={TOKEN}")
    assert first.status == 302 and first.getheader("Location") == "/"
    cookie = first.getheader("Set-Cookie").split(";")[0]
    assert cookie == f"fsm_balance_token_{panel.port}={TOKEN}" and "HttpOnly" in first.getheader("Set-Cookie")
    assert _get(panel.port, "/", cookie=cookie).status == 200
    assert _get(panel.port, "/", cookie=f"fsm_balance_token_{panel.port}=wrong").status == 403
