"""The control process's end of the panel process: spawn it, send to it, receive from it.

The panel process is a fresh interpreter (``python -m fsm_balance.gui.child FD``: like the
``spawn`` start method, but it does not import the caller's ``__main__`` again) that talks over
one socket pair wrapped in :class:`multiprocessing.connection.Connection` (pickled tuples); its
first message is the start arguments. Two daemon threads of
the control process serve it, so the tick never blocks on it:

- the sender thread takes what :meth:`PanelProcess.send` queued (a snapshot frame, a paused
  flag, a new spec) and pickles it into the pipe; between items, at :data:`POLL_PERIOD`, it
  calls ``idle()`` (the panel sends its new messages from there);
- the receiver thread reads the panel process's messages and hands them to ``on_message``;
  the replies a caller waits for (``ready``, ``error``, ``built``) go to :meth:`await_reply`.

When the panel process dies the pipe ends: the receiver calls ``on_exit(exitcode)`` once and
the run goes on without a panel. :meth:`stop` always returns: it asks the process to stop,
then terminates and kills it if it does not.
"""

from __future__ import annotations

import queue
import socket
import subprocess
import sys
import threading
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

POLL_PERIOD = 0.1  # [s] the sender's idle() period
STOP_TIMEOUT = 5.0  # [s] for the panel process to stop on request, then again after SIGTERM
REPLIES = ("ready", "error", "built", "exit")


class PanelProcess:
    """One panel process and the two threads that serve it."""

    def __init__(self, on_message: Callable[[tuple[Any, ...]], None], on_exit: Callable[[int | None], None],
                 idle: Callable[[], None]) -> None:
        self.on_message, self.on_exit, self.idle = on_message, on_exit, idle
        self.process: subprocess.Popen[bytes] | None = None
        self._conn: Connection | None = None
        self._outbox: queue.SimpleQueue[tuple[Any, ...] | None] = queue.SimpleQueue()
        self._replies: queue.SimpleQueue[tuple[Any, ...]] = queue.SimpleQueue()
        self._threads: list[threading.Thread] = []
        self.alive = False
        self._stopping = False

    def start(self, *args: Any) -> None:
        """Start ``fsm_balance.gui.child`` (it receives ``args`` first), then the threads."""
        ours, theirs = socket.socketpair()
        self.process = subprocess.Popen([sys.executable, "-m", "fsm_balance.gui.child", str(theirs.fileno())],
                                        pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
        theirs.close()
        conn = self._conn = Connection(ours.detach())
        self._outbox.put(("start", *args))
        self.alive = True
        for target, name in ((self._send_loop, "sender"), (self._receive_loop, "receiver")):
            thread = threading.Thread(target=target, args=(conn,), name=f"fsm_balance-panel-{name}", daemon=True)
            thread.start()
            self._threads.append(thread)

    def send(self, message: tuple[Any, ...]) -> None:
        """Queue ``message`` for the panel process (never blocks; dropped once it is gone)."""
        if self.alive:
            self._outbox.put(message)

    def await_reply(self, timeout: float) -> tuple[Any, ...]:
        """The next ``ready`` / ``error`` / ``built`` / ``exit`` message; ``("timeout",)`` after ``timeout`` [s]."""
        try:
            return self._replies.get(timeout=timeout)
        except queue.Empty:
            return ("timeout",)

    def _send_loop(self, conn: Connection) -> None:
        while True:
            try:
                item = self._outbox.get(timeout=POLL_PERIOD)
            except queue.Empty:
                item = ()
            if item is None:
                return
            try:
                if item:
                    conn.send(item)
                self.idle()
            except (OSError, ValueError):  # the pipe is gone: the receiver reports the exit
                return

    def _receive_loop(self, conn: Connection) -> None:
        while True:
            try:
                message = conn.recv()
            except (EOFError, OSError):
                break
            if message[0] in REPLIES:
                self._replies.put(message)
            else:
                self.on_message(message)
        self.alive = False
        process, code = self.process, None
        if process is not None:
            try:
                code = process.wait(STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                code = None
        self._replies.put(("exit", code))
        if not self._stopping:
            self.on_exit(code)

    def stop(self) -> None:
        """Ask the panel process to stop; terminate it (then kill it) if it does not; end the threads."""
        if self.process is None:
            return
        self._stopping = True
        if self.alive:
            self._outbox.put(("stop",))
        self._outbox.put(None)
        for end in (None, self.process.terminate, self.process.kill):
            if end is not None:
                end()
            try:
                self.process.wait(STOP_TIMEOUT)
                break
            except subprocess.TimeoutExpired:
                continue
        if self._conn is not None:
            self._conn.close()
        for thread in self._threads:
            thread.join(STOP_TIMEOUT)
        self._threads = []
        self.process = None
        self.alive = False
