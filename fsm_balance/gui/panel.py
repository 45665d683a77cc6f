"""The browser panel (viser), mc_rtc's RViz panel for fsm_balance: the control process's side.

Everything viser — the server, the token proxy, the scene, the folders, the drawing and the
plots — runs in a panel process of its own (:mod:`fsm_balance.gui.child`, spawned), so that
drawing does not take the GIL from the control loop. The control process keeps only what must
read the controller, and :class:`Panel` is what the runner holds:

- the :class:`~fsm_balance.gui.snapshot.Sampler` tick hook: per-tick plot rows, and a snapshot
  when the panel process asks for one (its render rate), queued with the new rows;
- :class:`~fsm_balance.gui.messages.ControllerMessages` (a tick hook) and
  :class:`~fsm_balance.gui.messages.PanelLogHandler` feeding :attr:`Panel.messages`, which the
  sender thread sends on when it changes;
- the :class:`~fsm_balance.gui.commands.CommandDispatcher`: the panel process's commands become
  ``ctl.post(kind, apply, **data)`` (applied at the start of the next tick), and the panel-owned
  flags (pause, reset) that the runner reads between ticks.

Threads of the control process: the loop (runner) owns the controller and runs the hooks; the
sender and receiver threads (:class:`~fsm_balance.gui.process.PanelProcess`) pickle and unpickle
messages and never read the controller. Once the panel is up (and after each Reset or reload) the
heap is frozen (:func:`gc.freeze`): a full collection then scans only what the run allocated
since, not the controller's whole object graph (tens of milliseconds, several late ticks; see
benchmarks/README.md, "The panel at real time"); :meth:`Panel.stop` unfreezes it. A panel process that dies is logged as an error and the
run goes on without it; :meth:`Panel.stop` always returns.
"""

from __future__ import annotations

import gc
import logging
import sys
import threading
from collections import deque
from typing import TYPE_CHECKING, Any

from fsm_balance.gui.commands import CommandDispatcher
from fsm_balance.gui.host import DEFAULT_HOST, PanelError, check_bind, is_loopback, resolve_host
from fsm_balance.gui.messages import HOST_LOGGER, ControllerMessages, MessageLog, PanelLogHandler
from fsm_balance.gui.process import PanelProcess
from fsm_balance.gui.snapshot import Frame, Sampler
from fsm_balance.gui.spec import PanelSpec, build_spec
from fsm_balance.gui.token_proxy import new_token

if TYPE_CHECKING:  # the controller imports MuJoCo and the whole stack
    from fsm_balance.control.controller import Controller

__all__ = ["Panel", "PanelError", "panel_token", "resolve_host"]

log = logging.getLogger("fsm_balance.gui")

START_TIMEOUT = 120.0  # [s] for the panel process to import viser, bind and build the scene
BUILD_TIMEOUT = 60.0  # [s] for a rebuild (--watch)


class Panel:
    """The viser panel of one run, drawn by its own process; see the module docstring."""

    def __init__(self, ctl: Controller, host: str = DEFAULT_HOST, port: int = 8080, token: str | None = None) -> None:
        check_bind(host)
        self.ctl = ctl
        self.host = host
        self.requested_port = int(port)
        self.token = token  # with a token, viser listens on loopback behind a TokenProxy on host:port
        self.bound_port: int | None = None
        self.viser_port: int | None = None  # viser's own port (behind the proxy when there is a token)
        self.frame_ms: deque[float] = deque(maxlen=2000)  # the panel process's draw cost per frame [ms]
        self._paused = threading.Event()
        self._reset = threading.Event()
        self.messages = MessageLog()  # outlives a reset or a reload: the Messages folder shows it
        self._messages_sent = -1
        self._log_handler = PanelLogHandler(self.messages)
        self._ctl_messages = ControllerMessages(self.messages)
        self.sampler = Sampler([], self._send_frame)
        self.commands = CommandDispatcher(self.post, lambda: self.sampler.reader)
        self.process = PanelProcess(self._on_message, self._on_exit, self._send_messages)

    # -- what the runner uses ----------------------------------------------------------------
    @property
    def paused(self) -> bool:
        """True while the user has paused the loop (the runner then skips ticks)."""
        return self._paused.is_set()

    def set_paused(self, value: bool) -> None:
        (self._paused.set if value else self._paused.clear)()
        self.process.send(("paused", bool(value)))

    def take_reset(self) -> bool:
        """True once per press of Reset: the runner then rebuilds the controller and calls :meth:`attach`."""
        if self._reset.is_set():
            self._reset.clear()
            return True
        return False

    def attach(self, ctl: Controller) -> None:
        """Follow a new controller of the same scenario (after Reset); call between ticks, from the loop's thread."""
        self._unhook()
        self.ctl = ctl
        self.sampler.restart()
        self.commands.reset()
        self._hook()
        _freeze_heap()

    def rebuild(self, ctl: Controller) -> None:
        """Follow a controller of another scenario (``--watch`` reloaded it): the panel process builds
        the scene, the FSM buttons and every folder again for it and the open tabs follow without a
        page reload; the messages are kept. Call between ticks, from the loop's thread."""
        spec = build_spec(ctl)  # a scene that cannot be drawn fails before anything is torn down
        self._unhook()
        self.ctl = ctl
        self.commands.reset()
        if self.process.alive:
            self.process.send(("spec", spec))
            reply = self.process.await_reply(BUILD_TIMEOUT)
            if reply[0] == "timeout":
                raise PanelError(f"the panel was not rebuilt within {BUILD_TIMEOUT:g} s")
            if reply[0] == "built" and reply[1] is not None:
                raise PanelError(f"the panel could not be rebuilt: {reply[1]}")
            self._messages_sent = -1  # the new Messages folder gets the whole list (an "exit" reply: it died, logged)
        self._new_sampler(spec)
        self._hook()
        _freeze_heap()

    def post(self, kind: str, apply: Any, **data: Any) -> None:
        """Queue a command on the current controller (applied at the start of its next tick)."""
        self.ctl.post(kind, apply, **data)

    @property
    def port(self) -> int:
        return self.bound_port if self.bound_port is not None else self.requested_port

    @property
    def url(self) -> str:
        """The address to open, with ``?token=`` when the panel has one (print it once: it is the key)."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}" + (f"/?token={self.token}" if self.token else "")

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> None:
        """Spawn the panel process (it binds, builds the scene and the GUI), then hook the tick."""
        spec = build_spec(self.ctl)  # before spawning: a bad scene fails without a server
        self.process.start(self.host, self.requested_port, self.token, spec)
        reply = self.process.await_reply(START_TIMEOUT)
        if reply[0] != "ready":
            self.process.stop()
            if reply[0] == "error":
                raise PanelError(str(reply[1]))
            if reply[0] == "timeout":
                raise PanelError(f"the panel process did not start within {START_TIMEOUT:g} s")
            raise PanelError(f"the panel process ended while starting (exit code {reply[-1]}); its error is above")
        self.bound_port, self.viser_port = int(reply[1]), int(reply[2])
        self._new_sampler(spec)
        logging.getLogger(HOST_LOGGER).addHandler(self._log_handler)
        self._hook()
        _freeze_heap()

    def stop(self) -> None:
        """Unhook the tick, stop the panel process (terminated if it does not stop)."""
        logging.getLogger(HOST_LOGGER).removeHandler(self._log_handler)
        self._unhook()
        self.process.stop()
        gc.unfreeze()

    # -- internals ---------------------------------------------------------------------------
    def _new_sampler(self, spec: PanelSpec) -> None:
        generation = self.sampler.generation + 1
        self.sampler = Sampler(list(spec.sensors), self._send_frame)
        self.sampler.generation = generation

    def _hook(self) -> None:
        self._ctl_messages.index = 0
        self.ctl.tick_hooks.extend((self.sampler, self._ctl_messages))
        self.sampler.publish(self.ctl)

    def _unhook(self) -> None:
        for hook in (self.sampler, self._ctl_messages):
            if hook in self.ctl.tick_hooks:
                self.ctl.tick_hooks.remove(hook)

    def _send_frame(self, frame: Frame) -> None:
        self.process.send(("frame", frame))

    def _send_messages(self) -> None:
        """The sender thread, between items: the Messages folder's content when it changed."""
        if self.messages.serial != self._messages_sent:
            payload = self.messages.since(max(self._messages_sent, 0))
            self._messages_sent = payload[0]
            self.process.send(("messages", payload))

    def _on_message(self, message: tuple[Any, ...]) -> None:
        """The receiver thread: a message of the panel process."""
        kind = message[0]
        if kind == "want":
            if message[1] is not None:
                self.frame_ms.append(float(message[1]))
            self.sampler.request()
        elif kind == "command":
            self.commands.dispatch(message[1], message[2], message[3])
        elif kind == "pause":
            self.set_paused(bool(message[1]))
        elif kind == "reset":
            self._reset.set()
        elif kind == "log":
            logging.getLogger(message[2]).log(int(message[1]), "%s", message[3])

    def _on_exit(self, code: int | None) -> None:
        if self.bound_port is None:  # while starting: start() raises
            return
        log.error("the panel process ended (exit code %s): the run goes on without the panel", code)


def _freeze_heap() -> None:
    """Collect (the previous controller too, after a Reset), then keep what is left out of later full collections."""
    gc.unfreeze()
    gc.collect()
    gc.freeze()


def panel_token(host: str, insecure: bool) -> str | None:
    """A fresh token for a panel on a non-loopback ``host``; None on loopback or with ``--insecure``."""
    if is_loopback(host):
        return None
    if insecure:
        print(f"WARNING: --insecure: the panel on {host} has no token.", file=sys.stderr, flush=True)
        return None
    return new_token()
