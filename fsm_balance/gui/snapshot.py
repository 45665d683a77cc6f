"""What the panel reads of the controller: a snapshot taken inside the tick, and plot samples.

The panel process never reads the controller. :class:`Sampler` is one of ``ctl.tick_hooks`` of
the control process: at the end of every tick it appends one row of plot samples (a few
microseconds) and samples the Plot elements of ``ctl.gui``, and, when the panel process has
asked for one, it copies what a frame needs into an immutable, picklable :class:`Snapshot` (tens
of microseconds, at the render rate only), the values of the ``ctl.gui`` elements read by their
getters included, and hands it with the plot rows since the last one (a :class:`Frame`) to
``send``, which queues it for the sender thread: the tick never waits for the panel process.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fsm_balance.control.metrics import cop_in_surface
from fsm_balance.gui.element_values import ElementReader, GuiFrame, PlotSampler
from fsm_balance.gui.rings import PLOT_HISTORY
from fsm_balance.solver.task import FrameTask, Task

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller

MIN_NORMAL_FORCE = 5.0  # [N] below this a contact counts as lifted (same as the metrics)
_NAN2, _NAN3 = [float("nan")] * 2, [float("nan")] * 3


@dataclass(frozen=True)
class TaskView:
    """One QP task as the Tasks folder shows it."""

    name: str
    type: str
    weight: float
    stiffness: float
    damping: float
    eval: float
    target: str | None  # "pose", "position", "orientation", "com": what a gizmo can edit
    position: np.ndarray | None = None  # [m] world target (orientation tasks: the frame's current position)
    rotation: np.ndarray | None = None  # (3, 3) world target


@dataclass(frozen=True)
class ContactView:
    """A contact of the controller's set, with its measured wrench."""

    surface: str
    env_surface: str
    rotation: np.ndarray  # (3, 3) world <- surface (simulated robot)
    position: np.ndarray  # (3,) [m] world
    half_extents: tuple[float, float]  # [m]
    force: np.ndarray | None  # (3,) [N] environment on robot, surface frame
    torque: np.ndarray | None  # (3,) [N.m] surface frame, about its origin

    @property
    def loaded(self) -> bool:
        return self.force is not None and float(self.force[2]) > MIN_NORMAL_FORCE

    def cop_world(self) -> np.ndarray | None:
        """The CoP [m] in world coordinates, None when the contact carries no load."""
        if not self.loaded:
            return None
        cop = cop_in_surface(self.force, self.torque)
        return self.position + self.rotation @ np.array([cop[0], cop[1], 0.0])

    def corners_world(self) -> np.ndarray:
        """(4, 3) [m] rectangle corners in world coordinates."""
        hx, hy = self.half_extents
        local = np.array([[-hx, -hy, 0.0], [hx, -hy, 0.0], [hx, hy, 0.0], [-hx, hy, 0.0]])
        return self.position + local @ self.rotation.T


@dataclass(frozen=True)
class FsmView:
    """One FSM level (main first, then nested Meta FSMs)."""

    name: str
    current: str
    next: str
    waiting: bool
    complete: bool
    active: bool  # a state is running (False after Interrupt)


@dataclass(frozen=True)
class Snapshot:
    """Everything one rendered frame needs, copied inside the tick."""

    generation: int  # bumped by Panel.attach / rebuild (a new controller)
    time: float  # [s] simulated
    ticks: int
    late_ticks: int
    status: str
    body_xpos: np.ndarray  # (nbody, 3) [m] simulated world, MuJoCo body order
    body_xquat: np.ndarray  # (nbody, 4) wxyz
    q_control: np.ndarray  # (nq,) the QP robot, pinocchio order
    com: np.ndarray  # (3,) [m] measured CoM
    com_reference: np.ndarray | None
    contacts: tuple[ContactView, ...]
    fsm: tuple[FsmView, ...]
    tasks: tuple[TaskView, ...]
    gui: GuiFrame  # the elements of ctl.gui and their values
    pushes: tuple[tuple[str, np.ndarray], ...]  # active pushes: (body, force [N] world)


def _task_view(task: Task) -> TaskView:
    target: str | None = None
    position = rotation = None
    if getattr(task, "stiffness", 0.0) > 0.0:
        if isinstance(task, FrameTask):
            target = {(0, 6): "pose", (0, 3): "position", (3, 6): "orientation"}.get((task.rows.start, task.rows.stop))
            rotation = np.array(task.target_rotation, dtype=float)
            position = (np.array(task.target_position, dtype=float) if target != "orientation"
                        else task.model.frame_pose(task.frame)[1].copy())
        elif task.placo_kind == "com" and hasattr(task, "target"):
            target = "com"
            position = np.array(task.target, dtype=float)
    return TaskView(task.name, type(task).__name__, float(task.weight), float(task.stiffness), float(task.damping),
                    float(task.eval()), target, position, rotation)


def capture(ctl: Controller, generation: int, reader: ElementReader) -> Snapshot:
    """Copy what a frame needs out of the controller (call from the control thread only)."""
    sim, data = ctl.sim, ctl.sim.data
    sites = sim.info.surface_sites
    contacts = []
    for contact in ctl.contacts.values():
        s = contact.robot_surface
        if s not in sites or s not in ctl.module.surfaces:
            continue
        w = ctl.observation.wrenches.get(s)
        sid = sites[s]
        contacts.append(ContactView(
            s, contact.env_surface, data.site_xmat[sid].reshape(3, 3).copy(), data.site_xpos[sid].copy(),
            ctl.module.surfaces[s].half_extents,
            None if w is None else np.array(w[0], dtype=float), None if w is None else np.array(w[1], dtype=float),
        ))
    fsm = tuple(FsmView(ex.name, ex.curr_state, ex.next_state, bool(ex.waiting), bool(ex.complete), ex.state is not None)
                for ex in ctl.executors)
    now = ctl.time
    pushes = tuple((p.body, np.array(p.force, dtype=float)) for p in ctl.pushes[-8:] if p.time <= now < p.time + p.duration)
    return Snapshot(
        generation=generation, time=float(now), ticks=int(ctl.ticks), late_ticks=int(ctl.metrics.late_ticks),
        status=str(ctl.status), body_xpos=data.xpos.copy(), body_xquat=data.xquat.copy(), q_control=np.array(ctl.q, dtype=float),
        com=np.array(ctl.real.com(), dtype=float),
        com_reference=None if ctl.com_reference is None else np.array(ctl.com_reference, dtype=float),
        contacts=tuple(contacts), fsm=fsm, tasks=tuple(_task_view(t) for t in ctl.solver.tasks),
        gui=reader.read(ctl.gui), pushes=pushes,
    )


class PlotRows:
    """Per-tick samples: time, CoM error (3) [m], then per surface CoP x/y [m] and normal force [N];
    kept (at most ``history``) until :meth:`drain`."""

    PER_SURFACE = ("cop_x", "cop_y", "fn")

    def __init__(self, surfaces: list[str], history: int = PLOT_HISTORY) -> None:
        self.surfaces = list(surfaces)
        self.columns = 4 + len(self.PER_SURFACE) * len(self.surfaces)
        self._pending: deque[list[float]] = deque(maxlen=history)

    def append(self, ctl: Controller) -> None:
        """One row from the tick that just ran (control thread; plain floats: a few microseconds)."""
        row = [float(ctl.time)]
        row += _NAN3 if ctl.com_reference is None else (ctl.real.com() - ctl.com_reference).tolist()
        for s in self.surfaces:
            sample = ctl.contact_samples.get(s)
            if sample is None:
                row += _NAN3
            else:
                fn = float(sample.normal_force)
                row += [*(np.asarray(sample.cop, dtype=float).tolist() if fn > MIN_NORMAL_FORCE else _NAN2), fn]
        self._pending.append(row)

    def drain(self) -> np.ndarray:
        """(n, columns) the rows since the last drain, oldest first."""
        rows = np.array(self._pending, dtype=float).reshape(-1, self.columns)
        self._pending.clear()
        return rows


@dataclass(frozen=True)
class Frame:
    """What goes to the panel process per snapshot: the snapshot and the plot rows since the last one."""

    snapshot: Snapshot
    rows: np.ndarray  # (n, PlotRows.columns)
    element_rows: dict[int, np.ndarray]  # Plot element token -> (n, 1 + series)


class Sampler:
    """The panel's tick hook: plot samples every tick, a :class:`Frame` to ``send`` when the panel process asks."""

    def __init__(self, surfaces: list[str], send: Callable[[Frame], None]) -> None:
        self.rows = PlotRows(surfaces)
        self.plots = PlotSampler()  # the Plot elements of ctl.gui
        self.reader = ElementReader()
        self.generation = 0
        self.send = send
        self._want = threading.Event()

    def __call__(self, ctl: Controller) -> None:
        self.rows.append(ctl)
        self.plots.append(ctl.gui, ctl.time)
        if self._want.is_set():
            self._want.clear()
            self.publish(ctl)

    def publish(self, ctl: Controller) -> None:
        """Take a snapshot now (control thread, or the runner thread between ticks)."""
        snap = capture(ctl, self.generation, self.reader)
        self.send(Frame(snap, self.rows.drain(), self.plots.drain()))

    def restart(self) -> None:
        """A new controller (after Reset): a new generation, the pending samples dropped."""
        self.generation += 1
        self.rows.drain()
        self.plots.clear()

    def request(self) -> None:
        """Ask the next tick for a snapshot (the receiver thread, for the panel process)."""
        self._want.set()
