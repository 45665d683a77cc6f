"""The panel's own GUI folders (mc_rtc's panel tabs): FSM, Push, Tasks, Plots, Scene.

What states, tasks and components register in ``ctl.gui`` is rendered by
:mod:`fsm_balance.gui.elements`, in folders of their own.

They live in the panel process. Every user action is sent to the control process as a command
(``panel.post(kind, extra, **data)``, see :mod:`fsm_balance.gui.commands`), which posts it with
``ctl.post`` to be applied by the next tick, so it is ordered and logged like a scripted one.
``update(snap)`` runs on the panel process's main thread and only writes GUI handles. Values the controller
changes by itself (a state setting a weight, a new target) are pushed to the widgets; values
the user types are posted. Server-side assignments fire the callbacks too (``client is None``):
those are ignored.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import viser
import viser.transforms as vtf

from fsm_balance.gui.ordered import in_order
from fsm_balance.gui.rings import Ring
from fsm_balance.gui.scene import FORCE_SCALE, node_name
from fsm_balance.gui.snapshot import PlotRows, Snapshot, TaskView

if TYPE_CHECKING:
    from fsm_balance.gui.view import PanelView

PUSH_DIRECTIONS = ("forward", "backward", "left", "right", "free")
PLOT_WINDOW = 10.0  # [s]
PLOT_POINTS = 400
EVAL_PERIOD = 0.5  # [s] how often task errors are refreshed
TARGET_TIMEOUT = 1.0  # [s] a gizmo pose sent and not yet seen in a snapshot is given up after this


def _set(handle: Any, attr: str, value: Any) -> None:
    """Assign a GUI prop only when it changes (each assignment is a websocket message)."""
    if getattr(handle, attr) != value:
        setattr(handle, attr, value)


def _from_user(event: Any) -> bool:
    return getattr(event, "client", None) is not None


class FsmFolder:
    """Current/next state, Next state (StepByStep), Force transition, Interrupt, Pause/Resume, Reset."""

    def __init__(self, panel: PanelView, gui: viser.GuiApi, states: list[str], initial: str) -> None:
        self.panel = panel
        with gui.add_folder("FSM"):
            self.current = gui.add_text("Current state", initial_value="", disabled=True)
            self.upcoming = gui.add_text("Upcoming state", initial_value="", disabled=True,
                                         hint="the state a waiting transition goes to")
            self.status = gui.add_markdown("")
            self.next_button = gui.add_button("Next state", disabled=True, icon=viser.Icon.PLAYER_TRACK_NEXT,
                                              hint="trigger the waiting transition (StepByStep / Strict)")
            self.choice = gui.add_dropdown("Force transition", options=states, initial_value=initial)
            self.force_button = gui.add_button("Force transition", hint="interrupt the current state and start the chosen one")
            self.interrupt_button = gui.add_button("Interrupt", hint="stop the current state; the FSM idles until a forced transition")
            self.pause_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, hint="freeze the control loop and the physics")
            self.reset_button = gui.add_button("Reset", color="red", icon=viser.Icon.REFRESH,
                                               hint="restart the scenario from its initial state")
        self.next_button.on_click(in_order(lambda _e: panel.post("next")))
        self.force_button.on_click(in_order(self._force))
        self.interrupt_button.on_click(in_order(lambda _e: panel.post("interrupt")))
        self.pause_button.on_click(in_order(lambda _e: panel.set_paused(not panel.paused)))
        self.reset_button.on_click(in_order(lambda _e: panel.request_reset()))

    def _force(self, _event: Any) -> None:
        name = str(self.choice.value)
        self.panel.post("force_transition", state=name)

    def update(self, snap: Snapshot) -> None:
        main = snap.fsm[0] if snap.fsm else None
        waiting = any(f.waiting for f in snap.fsm)
        idle = main is not None and not main.active and not main.complete
        self.current.value = (main.current + (" (interrupted)" if idle and main.current else "")) if main else ""
        upcoming = next((f.next for f in reversed(snap.fsm) if f.waiting), main.next if main else "")
        self.upcoming.value = upcoming or "—"
        lines = []
        if waiting:
            lines.append("**waiting** — press *Next state*")
        elif main is not None and main.complete:
            lines.append("FSM complete")
        elif idle:
            lines.append("idle: force a transition")
        for f in snap.fsm[1:]:
            lines.append(f"{f.name}: {f.current or '—'}" + (" (waiting)" if f.waiting else ""))
        _set(self.status, "content", "  \n".join(lines) or "running")
        _set(self.next_button, "disabled", not waiting)
        self.show_paused(self.panel.paused)

    def show_paused(self, paused: bool) -> None:
        _set(self.pause_button, "label", "Resume" if paused else "Pause")
        _set(self.pause_button, "icon", viser.Icon.PLAYER_PLAY if paused else viser.Icon.PLAYER_PAUSE)


class PushFolder:
    """A push like a scripted perturbation: body, direction, magnitude, duration."""

    def __init__(self, panel: PanelView, gui: viser.GuiApi, bodies: list[str], default_body: str) -> None:
        self.panel = panel
        with gui.add_folder("Push"):
            self.body = gui.add_dropdown("Body", options=bodies, initial_value=default_body)
            self.direction = gui.add_dropdown("Direction", options=PUSH_DIRECTIONS, initial_value="forward",
                                              hint="forward/backward/left/right: the robot's heading; free: a world vector")
            self.free = gui.add_vector3("Free direction", initial_value=(1.0, 0.0, 0.0), step=0.1, visible=False,
                                        hint="world frame; normalised")
            self.magnitude = gui.add_number("Magnitude [N]", initial_value=100.0, min=0.0, max=5000.0, step=1.0)
            self.duration = gui.add_number("Duration [s]", initial_value=0.1, min=0.001, max=10.0, step=0.001)
            self.button = gui.add_button("Push", color="orange", icon=viser.Icon.HAND_FINGER)
        self.direction.on_update(lambda _e: _set(self.free, "visible", self.direction.value == "free"))
        self.button.on_click(in_order(self._push))

    def _push(self, event: Any) -> None:
        body, direction = str(self.body.value), str(self.direction.value)
        magnitude, duration = float(self.magnitude.value), float(self.duration.value)
        free = tuple(float(v) for v in self.free.value)
        if not (magnitude > 0.0 and duration > 0.0) or (direction == "free" and not any(free)):
            if event.client is not None:
                event.client.add_notification("Push", "needs a magnitude > 0, a duration > 0 and a non-zero direction",
                                              color="red", auto_close_seconds=4.0)
            return
        self.panel.post("push", body=body, direction=direction, magnitude=magnitude, duration=duration,
                        free=list(free))


class _TaskEntry:
    """One task's sub-folder: weight, stiffness, damping, error, and its target gizmo."""

    def __init__(self, panel: PanelView, gui: viser.GuiApi, view: TaskView) -> None:
        self.panel = panel
        self.name = view.name
        self.kind = view.target
        self.seen = {"weight": view.weight, "stiffness": view.stiffness, "damping": view.damping}
        self.folder = gui.add_folder(view.name, expand_by_default=False)
        with self.folder:
            gui.add_markdown(f"`{view.type}`")
            self.inputs = {
                "weight": gui.add_number("Weight", initial_value=view.weight, min=0.0, step=_step(view.weight)),
                "stiffness": gui.add_number("Stiffness [1/s²]", initial_value=view.stiffness, min=0.0, step=_step(view.stiffness)),
                "damping": gui.add_number("Damping [1/s]", initial_value=view.damping, min=0.0, step=_step(view.damping)),
            }
            self.eval = gui.add_text("Error", initial_value=f"{view.eval:.4g}", disabled=True)
            self.show_gizmo = gui.add_checkbox("Target gizmo", initial_value=True) if self.kind else None
        for key, handle in self.inputs.items():
            handle.on_update(in_order(self._make_setter(key)))
        self.gizmo = None
        self.dragging = False
        self.sent: tuple[np.ndarray, float] | None = None  # the last position sent [m] and when, until a snapshot shows it
        self.seen_target = (view.position, view.rotation)
        if self.kind:
            rotation = view.rotation if view.rotation is not None else np.eye(3)
            self.gizmo = panel.server.scene.add_transform_controls(
                f"/targets/{node_name(view.name)}", scale=0.18, line_width=2.0,
                disable_rotations=self.kind in ("position", "com"),
                disable_axes=self.kind == "orientation", disable_sliders=self.kind == "orientation",
                position=view.position, wxyz=vtf.SO3.from_matrix(rotation).wxyz, depth_test=False)
            self.gizmo.on_update(self._on_gizmo)
            gizmo, toggle = self.gizmo, self.show_gizmo
            if toggle is not None:
                toggle.on_update(lambda _e: _set(gizmo, "visible", bool(toggle.value)))
        self.last_eval = time.monotonic()

    def _make_setter(self, key: str) -> Callable[[Any], None]:
        name = self.name

        def on_update(event: Any) -> None:
            if not _from_user(event):
                return
            self.panel.post("set_task", task=name, **{key: float(event.target.value)})

        return on_update

    async def _on_gizmo(self, event: Any) -> None:
        self.dragging = event.phase != "end"
        if event.phase == "start":
            return
        position = np.array(event.target.position, dtype=float)
        self.sent = (position, time.monotonic())
        self.panel.post("set_task_target", {"position": position, "wxyz": np.array(event.target.wxyz, dtype=float)},
                        task=self.name, target=self.kind)

    def _in_flight(self, view: TaskView) -> bool:
        """True while a sent gizmo pose has not reached the snapshots yet (the gizmo must not jump back)."""
        if self.sent is None:
            return False
        position, when = self.sent
        arrived = view.position is not None and np.allclose(view.position, position, atol=1e-4)
        if arrived or time.monotonic() - when > TARGET_TIMEOUT:
            self.sent = None
            return False
        return True

    def sync(self, view: TaskView) -> None:
        for key, handle in self.inputs.items():
            value = getattr(view, key)
            if value != self.seen[key]:
                self.seen[key] = value
                handle.value = value
        now = time.monotonic()
        if now - self.last_eval >= EVAL_PERIOD:
            self.last_eval = now
            self.eval.value = f"{view.eval:.4g}"
        if self.gizmo is None or self.dragging:
            return
        changed = any(a is not None and (b is None or not np.allclose(a, b, atol=1e-4))
                      for a, b in zip((view.position, view.rotation), self.seen_target))
        if changed and not self._in_flight(view):
            self.seen_target = (view.position, view.rotation)
            if view.position is not None:
                self.gizmo.position = view.position
            if view.rotation is not None and self.kind != "com":
                self.gizmo.wxyz = vtf.SO3.from_matrix(view.rotation).wxyz

    def remove(self) -> None:
        self.folder.remove()
        if self.gizmo is not None:
            self.gizmo.remove()


def _step(value: float) -> float:
    """A number-input step matching the magnitude of ``value``."""
    if not value > 0.0:
        return 0.1
    return float(10.0 ** (math.floor(math.log10(value)) - 2))


class TasksFolder:
    """The solver's active tasks; rebuilt when the set changes (a state starts or ends)."""

    def __init__(self, panel: PanelView, gui: viser.GuiApi) -> None:
        self.panel = panel
        self.gui = gui
        self.folder = gui.add_folder("Tasks", expand_by_default=False)
        self.entries: dict[str, _TaskEntry] = {}
        self.key: tuple[int, tuple[str, ...]] = (-1, ())

    def update(self, snap: Snapshot) -> None:
        key = (snap.generation, tuple(t.name for t in snap.tasks))
        if key != self.key:
            self.key = key
            for entry in self.entries.values():
                entry.remove()
            self.entries = {}
            with self.folder:
                for view in snap.tasks:
                    self.entries[view.name] = _TaskEntry(self.panel, self.gui, view)
            return
        for view in snap.tasks:
            self.entries[view.name].sync(view)


class PlotsFolder:
    """Live uPlot charts: CoM error, CoP per contact against its rectangle, normal forces."""

    COLORS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6", "#9a6324")

    def __init__(self, panel: PanelView, gui: viser.GuiApi, rows: Ring, surfaces: list[str],
                 half_extents: dict[str, tuple[float, float]]) -> None:
        self.gui = gui
        self.rows = rows  # PlotRows' columns, fed by the frames
        self.surfaces = list(surfaces)
        self.half_extents = half_extents
        self.folder = gui.add_folder("Plots", expand_by_default=False)
        with self.folder:
            self.live = gui.add_checkbox("Live", initial_value=True)
            self.com = self._plot("CoM error [mm]", ("x", "y", "z"))
        self.contact_plots: dict[str, Any] = {}
        self.force_plot: Any = None
        self.key: tuple[str, ...] | None = None

    def _plot(self, title: str, labels: tuple[str, ...], colors: tuple[str, ...] | None = None,
              dashed: tuple[bool, ...] | None = None) -> Any:
        colors = colors or self.COLORS
        series: list[dict[str, Any]] = [{"label": "t [s]"}]
        for i, label in enumerate(labels):
            s: dict[str, Any] = {"label": label, "stroke": colors[i % len(colors)], "width": 1.5, "spanGaps": False}
            if dashed and dashed[i]:
                s["dash"] = (6.0, 4.0)
                s["width"] = 1.0
            series.append(s)
        empty = tuple(np.zeros(1) for _ in range(len(labels) + 1))
        return self.gui.add_uplot(empty, tuple(series), title=title, aspect=1.6, scales={"x": {"time": False}},
                                  legend={"show": True})

    def _rebuild(self, surfaces: tuple[str, ...]) -> None:
        for plot in self.contact_plots.values():
            plot.remove()
        if self.force_plot is not None:
            self.force_plot.remove()
        self.contact_plots = {}
        with self.folder:
            for s in surfaces:
                self.contact_plots[s] = self._plot(f"CoP {s} [mm]", ("x", "y", "x max", "x min", "y max", "y min"),
                                                   colors=("#e6194b", "#4363d8", "#e6194b", "#e6194b", "#4363d8", "#4363d8"),
                                                   dashed=(False, False, True, True, True, True))
            colors = tuple(self.COLORS[i % len(self.COLORS)] for i in range(len(surfaces)))
            self.force_plot = self._plot("Normal force [N]", surfaces, colors) if surfaces else None

    def update(self, snap: Snapshot) -> None:
        surfaces = tuple(c.surface for c in snap.contacts if c.surface in self.surfaces)
        if surfaces != self.key:
            self.key = surfaces
            self._rebuild(surfaces)
        if not self.live.value:
            return
        rows = self.rows.window(PLOT_WINDOW, PLOT_POINTS)
        if len(rows) < 2:
            return
        t = rows[:, 0]
        self.com.data = (t, *(1e3 * rows[:, 1 + i] for i in range(3)))
        per = len(PlotRows.PER_SURFACE)
        forces = []
        for s in surfaces:
            o = 4 + per * self.surfaces.index(s)
            hx, hy = (1e3 * v for v in self.half_extents[s])
            ones = np.ones_like(t)
            self.contact_plots[s].data = (t, 1e3 * rows[:, o], 1e3 * rows[:, o + 1], hx * ones, -hx * ones, hy * ones, -hy * ones)
            forces.append(rows[:, o + 2])
        if self.force_plot is not None:
            self.force_plot.data = (t, *forces)


class SceneFolder:
    """What the 3D view shows."""

    def __init__(self, panel: PanelView, gui: viser.GuiApi) -> None:
        with gui.add_folder("Scene", expand_by_default=False):
            self.ghost = gui.add_checkbox("Control robot (ghost)", initial_value=False,
                                          hint="the QP's robot, integrated from the QP (position mode) or the observed one")
            self.forces = gui.add_checkbox("Contact forces", initial_value=True,
                                           hint=f"environment on robot, measured, ending at the CoP, {FORCE_SCALE * 1e3:g} mm/N; "
                                                "the states' arrows (references) with them")
            self.support = gui.add_checkbox("Support polygon", initial_value=True)
            self.com = gui.add_checkbox("CoM", initial_value=True)
        self.ghost.on_update(lambda _e: setattr(panel.ghost, "visible", bool(self.ghost.value)))
        self.forces.on_update(lambda _e: setattr(panel.overlays, "show_forces", bool(self.forces.value)))
        self.support.on_update(lambda _e: setattr(panel.overlays, "show_support", bool(self.support.value)))
        self.com.on_update(lambda _e: setattr(panel.overlays, "show_com", bool(self.com.value)))
