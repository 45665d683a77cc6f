"""The browser panel (viser), mc_rtc's RViz panel for fsm_balance.

Threads and what they may touch:
- the control loop (runner) owns the controller; the panel's :class:`Sampler` tick hook runs
  there and copies a snapshot when asked;
- viser's threads run the GUI callbacks: they only ``ctl.post(...)`` commands (applied at the
  start of the next tick) or flip panel-owned flags (pause, reset);
- the render thread draws at :attr:`Panel.RENDER_HZ` from the latest snapshot and refreshes
  the folders and plots; it never reads the controller.

The control loop must keep real time with the panel open: rendering is a few milliseconds per
frame off the tick, and the interpreter's GIL switch interval is lowered (5 → 1 ms) while the
panel runs so the control thread gets the GIL back promptly when its tick is due.
"""

from __future__ import annotations

import contextlib
import io
import logging
import sys
import threading
import time
from collections import deque
from typing import TYPE_CHECKING, Any

import viser

from fsm_balance.gui.camera import scene_view
from fsm_balance.gui.elements import ElementFolders
from fsm_balance.gui.folders import (
    FsmFolder,
    PlotsFolder,
    PushFolder,
    SceneFolder,
    TasksFolder,
)
from fsm_balance.gui.host import (
    DEFAULT_HOST,
    PanelError,
    check_bind,
    is_loopback,
    resolve_host,
)
from fsm_balance.gui.messages import (
    HOST_LOGGER,
    ControllerMessages,
    MessageLog,
    MessagesFolder,
    PanelLogHandler,
)
from fsm_balance.gui.scene import GhostRobot, Overlays, WorldView, build_display_model
from fsm_balance.gui.snapshot import Sampler, Snapshot
from fsm_balance.gui.token_proxy import TokenProxy, new_token

if TYPE_CHECKING:  # the controller imports MuJoCo and the whole stack
    from fsm_balance.control.controller import Controller

__all__ = ["Panel", "PanelError", "panel_token", "resolve_host"]

log = logging.getLogger("fsm_balance.gui")

SWITCH_INTERVAL = 0.001  # [s] GIL switch interval while the panel runs


class Panel:
    """The viser panel of one run: 3D view, FSM/Push/Tasks/Plots/Scene folders, and the folders of
    whatever the states, tasks and components put in ``ctl.gui``."""

    RENDER_HZ = 25.0
    PLOT_HZ = 5.0
    STATUS_HZ = 2.0

    def __init__(self, ctl: Controller, host: str = DEFAULT_HOST, port: int = 8080, token: str | None = None) -> None:
        check_bind(host)
        self.ctl = ctl
        self.host = host
        self.requested_port = int(port)
        self.token = token  # with a token, viser listens on loopback behind a TokenProxy on host:port
        self.server: viser.ViserServer | None = None
        self.proxy: TokenProxy | None = None
        self.frame_ms: deque[float] = deque(maxlen=2000)  # render cost per frame [ms]
        self._paused = threading.Event()
        self._reset = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._switch_interval = sys.getswitchinterval()
        self._errors: set[str] = set()
        self.messages = MessageLog()  # outlives a reset or a reload: the Messages folder reads it
        self._log_handler = PanelLogHandler(self.messages)
        self._ctl_messages = ControllerMessages(self.messages)

    # -- what the runner uses ----------------------------------------------------------------
    @property
    def paused(self) -> bool:
        """True while the user has paused the loop (the runner then skips ticks)."""
        return self._paused.is_set()

    def set_paused(self, value: bool) -> None:
        (self._paused.set if value else self._paused.clear)()
        self.fsm.show_paused(value)

    def request_reset(self) -> None:
        self._reset.set()

    def take_reset(self) -> bool:
        """True once per press of Reset: the runner then rebuilds the controller and calls :meth:`attach`."""
        if self._reset.is_set():
            self._reset.clear()
            return True
        return False

    def attach(self, ctl: Controller) -> None:
        """Follow a new controller (after Reset); call between ticks, from the loop's thread."""
        old = self.ctl
        if self.sampler in old.tick_hooks:
            old.tick_hooks.remove(self.sampler)
        if self._ctl_messages in old.tick_hooks:
            old.tick_hooks.remove(self._ctl_messages)
        self.ctl = ctl
        self.sampler.generation += 1
        self.sampler.plots.clear()
        self._ctl_messages.index = 0
        ctl.tick_hooks.extend((self.sampler, self._ctl_messages))
        self.sampler.publish(ctl)

    def rebuild(self, ctl: Controller) -> None:
        """Follow a controller of another scenario (``--watch`` reloaded it): the scene, the FSM
        buttons and every folder are built again for it and the open tabs follow without a page
        reload; the messages are kept. Call between ticks, from the loop's thread."""
        model, info = build_display_model(ctl)  # a scene that cannot be drawn fails before anything is torn down
        self._stop_render()
        old = self.ctl
        for hook in (self.sampler, self._ctl_messages):
            if hook in old.tick_hooks:
                old.tick_hooks.remove(hook)
        if self.server is None:
            raise PanelError("rebuild() before start(): the panel has no server yet")
        self.server.gui.reset()
        self.server.scene.reset()
        self.ctl = ctl
        self._build(self.server, model, info)
        self._ctl_messages.index = 0
        ctl.tick_hooks.extend((self.sampler, self._ctl_messages))
        self.sampler.publish(ctl)
        self._start_render()

    def post(self, kind: str, apply: Any, **data: Any) -> None:
        """Queue a command on the current controller (applied at the start of its next tick)."""
        self.ctl.post(kind, apply, **data)

    @property
    def port(self) -> int:
        if self.proxy is not None:
            return self.proxy.port
        return self.server.get_port() if self.server is not None else self.requested_port

    @property
    def url(self) -> str:
        """The address to open, with ``?token=`` when the panel has one (print it once: it is the key)."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}" + (f"/?token={self.token}" if self.token else "")

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> None:
        """Bind, build the scene and the GUI, hook the tick, start the render thread."""
        model, info = build_display_model(self.ctl)  # before binding: a bad scene fails without a server
        if self.token is not None:
            self.proxy = TokenProxy(self.host, self.requested_port, 0, self.token)
            try:
                self.proxy.start()
            except (OSError, OverflowError) as exc:  # OverflowError: a port beyond 65535
                self.proxy = None
                raise PanelError(f"cannot listen on {self.host}:{self.requested_port} ({getattr(exc, 'strerror', None) or exc}); "
                                 "pick another --host or --port") from None
        viser_host, viser_port = (DEFAULT_HOST, 0) if self.proxy is not None else (self.host, self.requested_port)
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner; the runner prints the URL
            server = viser.ViserServer(host=viser_host, port=viser_port, label="fsm_balance", verbose=False)
        if viser_port != 0 and server.get_port() != viser_port:
            server.stop()  # viser silently moves to the next free port: a test or a user would reach another panel
            raise PanelError(f"port {self.requested_port} is in use; pick another with --port (0: any free port)")
        if self.proxy is not None:
            self.proxy.upstream_port = server.get_port()
        server.request_share_url = _no_share_url  # type: ignore[method-assign]  # no public tunnel to a loopback panel
        self.server = server
        try:
            self._build(server, model, info)
        except BaseException:
            self.server = None
            server.stop()
            if self.proxy is not None:
                self.proxy.stop()
                self.proxy = None
            raise
        self.ctl.tick_hooks.extend((self.sampler, self._ctl_messages))
        self.sampler.publish(self.ctl)
        logging.getLogger(HOST_LOGGER).addHandler(self._log_handler)
        self._switch_interval = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch_interval, SWITCH_INTERVAL))
        self._start_render()

    def _start_render(self) -> None:
        self._stop.clear()
        self._thread = threading.Thread(target=self._render_loop, name="fsm_balance-panel", daemon=True)
        self._thread.start()

    def _stop_render(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None

    def _build(self, server: viser.ViserServer, model: Any, info: Any) -> None:
        """The scene and the GUI folders (mc_rtc's panel order: FSM first)."""
        ctl = self.ctl
        server.gui.configure_theme(control_layout="floating", control_width="medium", dark_mode=False, show_logo=False,
                                   show_share_button=False)
        sim = ctl.sim
        view = scene_view(sim.model, sim.data, sim.info.robot_body_ids, sim.info.root_body_id, sim.info.env_geom_ids,
                          server.initial_camera.fov)
        server.initial_camera.position = view.position
        server.initial_camera.look_at = view.look_at
        server.initial_camera.up = (0.0, 0.0, 1.0)
        self.model = model
        self.world = WorldView(server, model, info)
        self.ghost = GhostRobot(server, model, info)
        self.overlays = Overlays(server, model, info.floor_z)

        sensors = [fs.surface for fs in ctl.module.config.force_sensors.values()]
        self.sampler = Sampler(sensors)
        gui = server.gui
        self.status = gui.add_markdown("starting…")
        robot_bodies = [model.body(int(b)).name for b in info.robot_body_ids]
        default_body = next((b for b in (ctl.module.config.torso_body, info.root_body) if b in robot_bodies), robot_bodies[0])
        names = ctl.state_names()
        raw_states = ctl.scenario.config.states
        own = [str(k) for k in raw_states if str(k) in names] if isinstance(raw_states, dict) else []
        states = own + [n for n in names if n not in own]  # the scenario's states first, then the built-in types
        self.fsm = FsmFolder(self, gui, states, ctl.scenario.init if ctl.scenario.init in states else states[0])
        self.messages_folder = MessagesFolder(server, gui, self.messages)
        self.push = PushFolder(self, gui, robot_bodies, default_body)
        self.elements = ElementFolders(self, gui, self.sampler.element_plots)
        self.tasks = TasksFolder(self, gui)
        self.plots = PlotsFolder(self, gui, self.sampler.plots,
                                 {s: ctl.module.surfaces[s].half_extents for s in sensors if s in ctl.module.surfaces})
        self.scene_folder = SceneFolder(self, gui)

    def stop(self) -> None:
        """Stop rendering, unhook the tick, close the server."""
        self._stop_render()
        logging.getLogger(HOST_LOGGER).removeHandler(self._log_handler)
        for hook in (getattr(self, "sampler", None), self._ctl_messages):
            if hook is not None and hook in self.ctl.tick_hooks:
                self.ctl.tick_hooks.remove(hook)
        sys.setswitchinterval(self._switch_interval)
        if self.server is not None:
            self.server.stop()
            self.server = None
        if self.proxy is not None:
            self.proxy.stop()
            self.proxy = None

    # -- the render thread -------------------------------------------------------------------
    def _render_loop(self) -> None:
        period = 1.0 / self.RENDER_HZ
        plot_period, status_period = 1.0 / self.PLOT_HZ, 1.0 / self.STATUS_HZ
        last: Snapshot | None = None
        next_frame = time.perf_counter()
        next_plot = next_status = next_frame
        rate = _Rate()
        while not self._stop.is_set():
            self.sampler.request()
            snap = self.sampler.wait(last, period)
            now = time.perf_counter()
            self._guard("messages", self.messages_folder.update)
            if snap is not None and snap is not last:
                t0 = time.perf_counter()
                self._draw(snap)
                self.frame_ms.append((time.perf_counter() - t0) * 1e3)
                rate.add(now, snap)
                last = snap
            if snap is not None and now >= next_plot:
                next_plot = now + plot_period
                self._guard("plots", self.plots.update, snap)
                self._guard("element plots", self.elements.update_plots)
            if snap is not None and now >= next_status:
                next_status = now + status_period
                self._guard("status", self._status, snap, rate.factor())
            next_frame += period
            delay = next_frame - time.perf_counter()
            if delay > 0:
                self._stop.wait(delay)
            elif delay < -1.0:
                next_frame = time.perf_counter()

    def _draw(self, snap: Snapshot) -> None:
        """One frame; each part guarded on its own so one failure does not freeze the others."""
        for part in (self.world, self.ghost, self.overlays, self.fsm, self.tasks, self.elements):
            self._guard(type(part).__name__, part.update, snap)

    def _status(self, snap: Snapshot, factor: float | None) -> None:
        state = "**paused**" if self.paused else ("running" if snap.status == "running" else snap.status)
        rt = f" · {factor:.2f}× real time" if factor is not None and not self.paused else ""
        frame = sorted(self.frame_ms)[len(self.frame_ms) // 2] if self.frame_ms else 0.0
        self.status.content = (f"t = {snap.time:.2f} s · {state}{rt}  \n"
                               f"late ticks {snap.late_ticks} · frame {frame:.1f} ms")

    def _guard(self, what: str, fn: Any, *args: Any) -> None:
        """A failing frame must not stop the panel: log each kind of failure once."""
        try:
            fn(*args)
        except Exception as exc:
            key = f"{what}:{type(exc).__name__}"
            if key not in self._errors:
                self._errors.add(key)
                log.exception("panel %s update failed: %s", what, exc)


def panel_token(host: str, insecure: bool) -> str | None:
    """A fresh token for a panel on a non-loopback ``host``; None on loopback or with ``--insecure``."""
    if is_loopback(host):
        return None
    if insecure:
        print(f"WARNING: --insecure: the panel on {host} has no token.", file=sys.stderr, flush=True)
        return None
    return new_token()


def _no_share_url(*_args: Any, **_kwargs: Any) -> None:
    """viser's share button opens a public tunnel to the panel; refused (the panel can move the robot)."""
    log.warning("panel: share URL requested and refused")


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
