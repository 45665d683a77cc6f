"""The panel process: viser's server (behind the token proxy when there is a token), the panel
drawn at :data:`RENDER_HZ`, the GUI callbacks sent back to the control process as commands.

Started by :class:`~fsm_balance.gui.process.PanelProcess` as ``python -m
fsm_balance.gui.child FD`` (FD: its end of the socket pair); the first message is ``("start",
host, port, token, spec)``. It binds first and answers ``("ready", port, viser_port)`` or
``("error", text)`` (a port in use, a scene that cannot be built). Then its main thread loops:
ask for a snapshot (``("want", last frame cost [ms])``), handle what arrives until the frame is
due (frames, messages, the paused flag, a new spec, stop), draw. A reader thread only queues
what the pipe brings; viser's threads only send commands. Its WARNING and ERROR log records go
to the control process (``("log", level, logger, text)``), which logs them: they reach the
Messages folder and stderr like the control process's own. It ignores SIGINT (the control
process stops it) and ends when the pipe does.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import queue
import signal
import sys
import threading
import time
import traceback
from collections import deque
from multiprocessing.connection import Connection
from typing import Any

import viser

from fsm_balance.gui.host import DEFAULT_HOST, PanelError
from fsm_balance.gui.snapshot import Snapshot
from fsm_balance.gui.spec import PanelSpec
from fsm_balance.gui.token_proxy import TokenProxy
from fsm_balance.gui.view import PanelView

log = logging.getLogger("fsm_balance.gui")

RENDER_HZ = 25.0
NICE = 10  # the panel process yields the CPU to the control loop when the cores are busy
PLOT_HZ = 5.0
STATUS_HZ = 2.0


class _Link:
    """The pipe's sending end, shared by the main thread and viser's callback threads."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self._lock = threading.Lock()

    def send(self, message: tuple[Any, ...]) -> None:
        with self._lock:
            try:
                self.conn.send(message)
            except (OSError, ValueError):  # the control process is gone: the reader ends the loop
                pass


class _ForwardLogs(logging.Handler):
    """WARNING and ERROR records of ``fsm_balance.*`` to the control process; tracebacks to stderr."""

    def __init__(self, link: _Link) -> None:
        super().__init__(logging.WARNING)
        self.link = link

    def emit(self, record: logging.LogRecord) -> None:
        try:
            text = record.getMessage()
        except Exception:  # a bad format string must not break the logging call
            text = str(record.msg)
        self.link.send(("log", record.levelno, record.name, text))
        if record.exc_info:
            traceback.print_exception(*record.exc_info)


def _serve(host: str, port: int, token: str | None) -> tuple[viser.ViserServer, TokenProxy | None]:
    """Bind (the proxy on host:port with a token, else viser there); :class:`PanelError` when it cannot."""
    proxy = None
    if token is not None:
        proxy = TokenProxy(host, port, 0, token)
        try:
            proxy.start()
        except (OSError, OverflowError) as exc:  # OverflowError: a port beyond 65535
            raise PanelError(f"cannot listen on {host}:{port} ({getattr(exc, 'strerror', None) or exc}); "
                             "pick another --host or --port") from None
    viser_host, viser_port = (DEFAULT_HOST, 0) if proxy is not None else (host, port)
    with contextlib.redirect_stdout(io.StringIO()):  # viser's banner; the runner prints the URL
        server = viser.ViserServer(host=viser_host, port=viser_port, label="fsm_balance", verbose=False)
    if viser_port != 0 and server.get_port() != viser_port:
        server.stop()  # viser silently moves to the next free port: a test or a user would reach another panel
        raise PanelError(f"port {port} is in use; pick another with --port (0: any free port)")
    if proxy is not None:
        proxy.upstream_port = server.get_port()
    server.request_share_url = _no_share_url  # type: ignore[method-assign]  # no public tunnel to a loopback panel
    return server, proxy


def _no_share_url(*_args: Any, **_kwargs: Any) -> None:
    """viser's share button opens a public tunnel to the panel; refused (the panel can move the robot)."""
    log.warning("panel: share URL requested and refused")


def main(conn: Connection, host: str, port: int, token: str | None, spec: PanelSpec) -> None:
    """The panel process's entry point (see the module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.nice(NICE)
    link = _Link(conn)
    root = logging.getLogger("fsm_balance")
    root.addHandler(_ForwardLogs(link))
    root.propagate = False
    try:
        server, proxy = _serve(host, port, token)
    except PanelError as exc:
        link.send(("error", str(exc)))
        return
    try:
        view = PanelView(server, link.send)
        try:
            view.build(spec)
        except Exception as exc:
            link.send(("error", f"the panel cannot be built: {type(exc).__name__}: {exc}"))
            return
        link.send(("ready", proxy.port if proxy is not None else server.get_port(), server.get_port()))
        RenderLoop(conn, link, view).run()
    finally:
        server.stop()
        if proxy is not None:
            proxy.stop()


class RenderLoop:
    """The panel process's main loop: one snapshot asked for and drawn per frame."""

    def __init__(self, conn: Connection, link: _Link, view: PanelView) -> None:
        self.link, self.view = link, view
        self.inbox: queue.SimpleQueue[tuple[Any, ...]] = queue.SimpleQueue()
        self.stopped = False
        self.waiting = False  # a snapshot was asked for and has not arrived
        threading.Thread(target=self._read, args=(conn,), name="fsm_balance-panel-reader", daemon=True).start()

    def _read(self, conn: Connection) -> None:
        while True:
            try:
                self.inbox.put(conn.recv())
            except (EOFError, OSError):
                self.inbox.put(("stop",))
                return

    def run(self) -> None:
        period, plot_period, status_period = 1.0 / RENDER_HZ, 1.0 / PLOT_HZ, 1.0 / STATUS_HZ
        next_frame = next_plot = next_status = time.perf_counter()
        rate = _Rate()
        while not self.stopped:
            if not self.waiting:
                self.link.send(("want", self.view.frame_ms[-1] if self.view.frame_ms else None))
                self.waiting = True
            next_frame += period
            fresh = self._pump(next_frame)
            now = time.perf_counter()
            if fresh and self.view.snapshot is not None:
                self.view.draw()
                rate.add(now, self.view.snapshot)
            if now >= next_plot:
                next_plot = now + plot_period
                self.view.draw_plots()
            if now >= next_status:
                next_status = now + status_period
                self.view.show_status(rate.factor())
            if now - next_frame > 1.0:
                next_frame = now

    def _pump(self, until: float) -> bool:
        """Handle what arrives until ``until`` (perf_counter [s]); True when a frame came."""
        fresh = False
        while not self.stopped:
            timeout = until - time.perf_counter()
            if timeout <= 0.0:
                break
            try:
                message = self.inbox.get(timeout=timeout)
            except queue.Empty:
                break
            fresh = self._handle(message) or fresh
        return fresh

    def _handle(self, message: tuple[Any, ...]) -> bool:
        kind = message[0]
        if kind == "frame":
            self.view.guard("frame", self.view.receive, message[1])
            self.waiting = False
            return True
        if kind == "messages":
            self.view.show_messages(message[1])
        elif kind == "paused":
            self.view.guard("pause", self.view.show_paused, bool(message[1]))
        elif kind == "spec":
            self.link.send(("built", self._build(message[1])))
            self.waiting = False
        elif kind == "stop":
            self.stopped = True
        return False

    def _build(self, spec: PanelSpec) -> str | None:
        try:
            self.view.build(spec)
        except Exception as exc:
            log.exception("panel rebuild failed: %s", exc)
            return f"{type(exc).__name__}: {exc}"
        return None


class _Rate:
    """Simulated seconds per wall second over the last few seconds."""

    def __init__(self, window: float = 2.0) -> None:
        self.window = window
        self.samples: deque[tuple[float, float, int]] = deque()

    def add(self, wall: float, snap: Snapshot) -> None:
        if self.samples and self.samples[-1][2] != snap.generation:
            self.samples.clear()
        self.samples.append((wall, snap.time, snap.generation))
        while self.samples and wall - self.samples[0][0] > self.window:
            self.samples.popleft()

    def factor(self) -> float | None:
        if len(self.samples) < 2:
            return None
        (w0, t0, _), (w1, t1, _) = self.samples[0], self.samples[-1]
        return (t1 - t0) / (w1 - w0) if w1 > w0 else None


def _entry(fd: int) -> None:
    conn = Connection(fd)
    try:
        kind, host, port, token, spec = conn.recv()
    except (EOFError, OSError):
        return
    if kind == "start":
        main(conn, host, port, token, spec)
    conn.close()


if __name__ == "__main__":
    _entry(int(sys.argv[1]))
