"""The README's recipe for a log in a browser: ``rerun --serve-web --bind 127.0.0.1 RUN.rrd`` serves
rerun's web viewer and its gRPC proxy on loopback only.

That the viewer then draws the recording with its blueprint was checked once by eye in headless
Chromium (a screenshot); it is not asserted here: the viewer draws everything, text included, into
one WebGL canvas (no DOM to query) and takes minutes to start under a software rasterizer.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from conftest import ROOT, SCENARIO
from test_panel_ws import _listening_addresses


def _free_ports(count: int) -> list[int]:
    """``count`` distinct free loopback ports: all held bound until all are picked (picked one after
    another, the kernel may hand the same released port out twice)."""
    with contextlib.ExitStack() as stack:
        sockets = [stack.enter_context(socket.socket()) for _ in range(count)]
        for s in sockets:
            s.bind(("127.0.0.1", 0))
        return [int(s.getsockname()[1]) for s in sockets]


@pytest.mark.slow
def test_serve_web_on_loopback(tmp_path: Path) -> None:
    rrd = tmp_path / "x.rrd"
    subprocess.run([sys.executable, "-m", "fsm_balance.cli", "run", str(SCENARIO), "--headless", "--duration", "0.2",
                    "--log", str(rrd)], cwd=ROOT, check=True, capture_output=True, timeout=120)
    web, grpc = _free_ports(2)
    # `python -m rerun` runs the rerun binary as its child: a session of its own lets the test end both
    # (terminating the wrapper alone leaves the server running, its ports and a core taken)
    proc = subprocess.Popen([sys.executable, "-m", "rerun", "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web),
                             "--port", str(grpc), str(rrd)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        page = b""
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not page:
            try:
                page = urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=5.0).read()
            except OSError:
                time.sleep(0.5)
        assert b"rerun" in page.lower(), "rerun's web viewer page was not served"
        for port in (web, grpc):
            assert _listening_addresses(port) == {"0100007F"}, f"port {port} listens beyond loopback"
    finally:
        with contextlib.suppress(ProcessLookupError):  # the whole session already ended
            os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(10)
