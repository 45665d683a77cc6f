"""The run log's 3D view (``/world``): base pose, CoM, stick-figure skeletons and contact surfaces.

Sampled at ``log.pose_rate`` [Hz] (reading pinocchio's placements costs ~40 µs per robot), each
part on its own tick of the cycle so no tick pays for all of them; buffered as numpy rows and
sent with rerun's column API (``Transform3D``, ``Points3D``, ``LineStrips3D``) once an entity
holds ``capacity`` rows (one chunk per entity and ``capacity`` poses) and at close. What does
not change (colours, radii, the surfaces' labels, the axes) is logged once, static.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr

from fsm_balance.log.entries import SIM_TIME, TICK, Job

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller
    from fsm_balance.robot.model import RobotModel

ROBOT_COLOR = [70, 110, 200]
CONTROL_COLOR = [240, 150, 40, 140]


class Rows:
    """Rows of ``width`` floats with their times, for one 3D entity."""

    def __init__(self, width: int, capacity: int) -> None:
        self.capacity = capacity  # rows at which the entity is due for a flush
        self.t = np.empty(capacity)  # [s]
        self.tick = np.empty(capacity, dtype=np.int64)
        self.values = np.empty((capacity, width))
        self.n = 0

    def row(self, t: float, tick: int) -> np.ndarray:
        """The next row to fill (a view into the buffer)."""
        n = self.n
        if n == self.t.shape[0]:
            cap = 2 * n
            self.t, self.tick = np.resize(self.t, cap), np.resize(self.tick, cap)
            self.values = np.resize(self.values, (cap, self.values.shape[1]))
        self.t[n], self.tick[n] = t, tick
        self.n = n + 1
        return self.values[n]

    def take(self, every_row: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(t, tick, values (n, width)), copies of the buffered rows, emptied, once they fill a chunk
        (any rows with ``every_row``); None otherwise."""
        n = self.n
        if n == 0 or (n < self.capacity and not every_row):
            return None
        self.n = 0
        return self.t[:n].copy(), self.tick[:n].copy(), self.values[:n].copy()


@dataclass(frozen=True)
class Skeleton:
    """A stick figure as line strips along the kinematic chains: each pose row holds the points
    ``table[order]`` (``table``: the joint origins, then the surface frames' positions), cut into
    strips of ``lengths`` points. A point shared by two segments is written once per chain, not
    once per segment (23 points instead of 36 for JVRC-1)."""

    read: tuple[int, ...]  # joints whose origins are read
    frames: tuple[int, ...]  # surface frames, at table rows njoints + k
    order: np.ndarray  # (points,) rows of the table, strip after strip
    lengths: tuple[int, ...]  # points per strip


def skeleton_chains(model: RobotModel) -> Skeleton:
    """The stick figure of ``model``: joint-to-joint segments and joint-to-surface end segments,
    joined into chains from the floating base. Joints at their parent's origin (hip, ankle, wrist
    chains) are merged into it: half as many placements to read per pose."""
    pin_model = model.model
    parents = list(pin_model.parents)

    def distinct(j: int) -> bool:
        return float(np.linalg.norm(pin_model.jointPlacements[j].translation)) > 1e-9

    def anchor(j: int) -> int:
        while j > 1 and not distinct(j):
            j = parents[j]
        return j

    kept = [j for j in range(2, pin_model.njoints) if distinct(j)]
    frames = [model.frame_id(name) for name in model.module.surfaces if model.has_frame(name)]
    children: dict[int, list[int]] = {}
    for j in kept:
        children.setdefault(anchor(parents[j]), []).append(j)
    for k, fid in enumerate(frames):
        children.setdefault(anchor(pin_model.frames[fid].parentJoint), []).append(pin_model.njoints + k)
    strips: list[list[int]] = []

    def walk(node: int, strip: list[int]) -> None:
        kids = children.get(node, [])
        if not kids:
            strips.append(strip)
            return
        walk(kids[0], [*strip, kids[0]])
        for kid in kids[1:]:
            walk(kid, [node, kid])

    walk(1, [1])
    strips = [st for st in strips if len(st) > 1]
    read = tuple(sorted({1, *kept, *(anchor(pin_model.frames[fid].parentJoint) for fid in frames)}))
    order = np.array([n for st in strips for n in st], dtype=int)
    return Skeleton(read, tuple(frames), order, tuple(len(st) for st in strips))


class World:
    """Buffers the 3D entities of the measured and the control robot."""

    def __init__(self, rec: rr.RecordingStream, ctl: Controller, capacity: int, every: int) -> None:
        self.every = every  # [ticks] between poses
        self.models = {"robot": ctl.real, "control": ctl.robot}
        self.figures = {which: skeleton_chains(model) for which, model in self.models.items()}
        self.points = {which: np.zeros((model.model.njoints + len(self.figures[which].frames), 3))
                       for which, model in self.models.items()}  # joint origins, then surface frames [m], scratch
        self.skeletons = {which: Rows(3 * len(f.order), capacity) for which, f in self.figures.items()}
        self.surfaces = {name: s.corners() for name, s in ctl.module.surfaces.items() if ctl.real.has_frame(name)}
        self.surface_rows = Rows(len(self.surfaces) * 15, capacity)
        self.base = Rows(7, capacity)
        self.com = Rows(3, capacity)
        self.com_reference = Rows(3, capacity)
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("/world/robot/base", rr.TransformAxes3D(axis_length=0.2), static=True)
        rec.log("/world/com", rr.Points3D.from_fields(colors=[[230, 60, 60]], radii=[0.02]), static=True)
        rec.log("/world/com_reference", rr.Points3D.from_fields(colors=[[40, 180, 80]], radii=[0.015]), static=True)
        for which, color in (("robot", ROBOT_COLOR), ("control", CONTROL_COLOR)):
            rec.log(f"/world/{which}/skeleton", rr.LineStrips3D.from_fields(colors=[color], radii=[0.008]), static=True)
        rec.log("/world/robot/surfaces", rr.LineStrips3D.from_fields(colors=[[40, 160, 90]], radii=[0.004], labels=list(self.surfaces)),
                static=True)

    def attach(self, ctl: Controller) -> None:
        """Follow a new controller (the panel's Reset): same robot, new models."""
        self.models = {"robot": ctl.real, "control": ctl.robot}

    def sample(self, ctl: Controller, t: float, tick: int) -> None:
        phase = tick % self.every
        for k, which in enumerate(("robot", "control")):
            if phase == k * self.every // 3:
                self._skeleton(which, self.skeletons[which].row(t, tick))
        if phase == 0:
            self.base.row(t, tick)[:] = ctl.observation.q[0:7]
            self.com.row(t, tick)[:] = ctl.real.com()
            if ctl.com_reference is not None:
                self.com_reference.row(t, tick)[:] = ctl.com_reference
        if phase == 2 * self.every // 3:
            r = self.surface_rows.row(t, tick).reshape(-1, 5, 3)
            for k, (name, corners) in enumerate(self.surfaces.items()):
                R, p = ctl.real.frame_pose(name)
                world = corners @ R.T + p
                r[k, :4] = world
                r[k, 4] = world[0]

    def _skeleton(self, which: str, row: np.ndarray) -> None:
        figure = self.figures[which]
        model = self.models[which]
        data = model.data
        oMi, oMf = data.oMi, data.oMf
        pts = self.points[which]
        for j in figure.read:
            pts[j] = oMi[j].translation
        n = model.model.njoints
        for k, fid in enumerate(figure.frames):
            pts[n + k] = oMf[fid].translation
        row.reshape(-1, 3)[:] = pts[figure.order]

    def take(self, every_row: bool = False) -> list[Job]:
        """Send jobs for the entities whose rows fill a chunk (all of them with ``every_row``), emptied."""
        jobs: list[Job] = []
        for path, rows, kind in (("/world/robot/base", self.base, "transform"), ("/world/com", self.com, "points"),
                                 ("/world/com_reference", self.com_reference, "points")):
            if (part := rows.take(every_row)) is not None:
                jobs.append(partial(_send, path=path, part=part, kind=kind, lengths=()))
        for which, rows in self.skeletons.items():
            if (part := rows.take(every_row)) is not None and self.figures[which].lengths:
                jobs.append(partial(_send, path=f"/world/{which}/skeleton", part=part, kind="strips", lengths=self.figures[which].lengths))
        if (part := self.surface_rows.take(every_row)) is not None and self.surfaces:
            jobs.append(partial(_send, path="/world/robot/surfaces", part=part, kind="strips", lengths=(5,) * len(self.surfaces)))
        return jobs


def _send(rec: rr.RecordingStream, *, path: str, part: tuple[np.ndarray, np.ndarray, np.ndarray], kind: str,
          lengths: tuple[int, ...]) -> None:
    """One entity's rows: a base pose (translation, quaternion xyzw), points, or line strips of ``lengths`` points a row."""
    t, tick, v = part
    index = [rr.TimeColumn(SIM_TIME, duration=t), rr.TimeColumn(TICK, sequence=tick)]
    if kind == "transform":
        columns = rr.Transform3D.columns(translation=v[:, :3], quaternion=v[:, 3:7])
    elif kind == "points":
        columns = rr.Points3D.columns(positions=v)
    else:
        points = v.reshape(v.shape[0], -1, 3)
        if len(set(lengths)) == 1:
            strips: np.ndarray | list[np.ndarray] = points.reshape(-1, lengths[0], 3)
        else:
            cuts = np.cumsum(lengths)[:-1]
            strips = [strip for row in points for strip in np.split(row, cuts)]
        columns = rr.LineStrips3D.columns(strips=strips).partition([len(lengths)] * v.shape[0])
    rec.send_columns(path, indexes=index, columns=columns)
