"""The panel process's panel: the viser scene and folders of one :class:`~fsm_balance.gui.spec.PanelSpec`,
drawn from the snapshots the control process sends.

:class:`PanelView` is what the folders call back: :meth:`PanelView.post` sends a command
(``kind``, the logged ``data``, the ``extra`` needed to apply it) to the control process, which
posts it on the controller (:mod:`fsm_balance.gui.commands`); Pause and Reset send requests for
the panel-owned flags. Nothing here reads a controller. Every method runs on the panel
process's main thread (:mod:`fsm_balance.gui.child`).
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Callable
from typing import Any

import viser

from fsm_balance.gui.elements import ElementFolders
from fsm_balance.gui.folders import FsmFolder, PlotsFolder, PushFolder, SceneFolder, TasksFolder
from fsm_balance.gui.messages import MessagesFolder
from fsm_balance.gui.rings import Ring
from fsm_balance.gui.scene import GhostRobot, Overlays, WorldView
from fsm_balance.gui.snapshot import Frame, PlotRows, Snapshot
from fsm_balance.gui.spec import CAMERA_FOV, PanelSpec

log = logging.getLogger("fsm_balance.gui")


class PanelView:
    """The scene and the folders on ``server``; ``send`` goes to the control process."""

    def __init__(self, server: viser.ViserServer, send: Callable[[tuple[Any, ...]], None]) -> None:
        self.server = server
        self.send = send
        self.paused = False  # as the control process last reported it
        self.snapshot: Snapshot | None = None
        self.frame_ms: deque[float] = deque(maxlen=200)  # draw cost per frame [ms]
        self._errors: set[str] = set()
        self._built = False

    # -- what the folders call ---------------------------------------------------------------
    def post(self, kind: str, extra: dict[str, Any] | None = None, **data: Any) -> None:
        """A command for the controller's next tick (``data`` is logged with it)."""
        self.send(("command", kind, data, extra or {}))

    def set_paused(self, value: bool) -> None:
        self.send(("pause", bool(value)))

    def request_reset(self) -> None:
        self.send(("reset",))

    def show_paused(self, value: bool) -> None:
        self.paused = value
        if self._built:
            self.fsm.show_paused(value)

    # -- build -------------------------------------------------------------------------------
    def build(self, spec: PanelSpec) -> None:
        """The scene and the GUI folders (mc_rtc's panel order: FSM first); replaces a previous build."""
        server = self.server
        if self._built:
            self._built = False
            server.gui.reset()
            server.scene.reset()
        server.gui.configure_theme(control_layout="floating", control_width="medium", dark_mode=False, show_logo=False,
                                   show_share_button=False)
        server.initial_camera.fov = CAMERA_FOV
        server.initial_camera.position = spec.camera.position
        server.initial_camera.look_at = spec.camera.look_at
        server.initial_camera.up = (0.0, 0.0, 1.0)
        model, info = spec.model, spec.info
        self.world = WorldView(server, model, info)
        self.ghost = GhostRobot(server, model, info)
        self.overlays = Overlays(server, model, info.floor_z)
        self.plot_rows = Ring(PlotRows(list(spec.sensors)).columns)
        gui = server.gui
        self.status = gui.add_markdown("starting…")
        self.fsm = FsmFolder(self, gui, list(spec.states), spec.initial)
        self.messages_folder = MessagesFolder(server, gui)
        self.push = PushFolder(self, gui, list(spec.robot_bodies), spec.default_body)
        self.elements = ElementFolders(self, gui)
        self.tasks = TasksFolder(self, gui)
        self.plots = PlotsFolder(self, gui, self.plot_rows, list(spec.sensors), spec.half_extents)
        self.scene_folder = SceneFolder(self, gui)
        self.snapshot = None
        self._built = True
        self.fsm.show_paused(self.paused)

    # -- frames ------------------------------------------------------------------------------
    def receive(self, frame: Frame) -> None:
        """A frame from the control process: the rows into the rings, the snapshot kept for :meth:`draw`."""
        snap = frame.snapshot
        if self.snapshot is not None and snap.generation != self.snapshot.generation:
            self.plot_rows.clear()
            self.elements.clear_plots()
        self.plot_rows.extend(frame.rows)
        self.elements.extend_plots(frame.element_rows)
        self.snapshot = snap

    def draw(self) -> None:
        """One frame of the latest snapshot; each part guarded on its own so one failure does not freeze the others."""
        snap = self.snapshot
        if snap is None or not self._built:
            return
        t0 = time.perf_counter()
        for part in (self.world, self.ghost, self.overlays, self.fsm, self.tasks, self.elements):
            self.guard(type(part).__name__, part.update, snap)
        self.frame_ms.append((time.perf_counter() - t0) * 1e3)

    def draw_plots(self) -> None:
        if self.snapshot is not None and self._built:
            self.guard("plots", self.plots.update, self.snapshot)
            self.guard("element plots", self.elements.update_plots)

    def show_messages(self, payload: tuple[Any, ...]) -> None:
        if self._built:
            self.guard("messages", self.messages_folder.update, payload)

    def show_status(self, factor: float | None) -> None:
        snap = self.snapshot
        if snap is None or not self._built:
            return
        state = "**paused**" if self.paused else ("running" if snap.status == "running" else snap.status)
        rt = f" · {factor:.2f}× real time" if factor is not None and not self.paused else ""
        frame = sorted(self.frame_ms)[len(self.frame_ms) // 2] if self.frame_ms else 0.0
        self.status.content = (f"t = {snap.time:.2f} s · {state}{rt}  \n"
                               f"late ticks {snap.late_ticks} · frame {frame:.1f} ms")

    def guard(self, what: str, fn: Callable[..., Any], *args: Any) -> None:
        """A failing frame must not stop the panel: log each kind of failure once."""
        try:
            fn(*args)
        except Exception as exc:
            key = f"{what}:{type(exc).__name__}"
            if key not in self._errors:
                self._errors.add(key)
                log.exception("panel %s update failed: %s", what, exc)
