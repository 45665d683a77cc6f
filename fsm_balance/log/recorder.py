"""The run log: every tick of a run into a rerun ``.rrd`` file, cheaply.

``Recorder(path)`` opens the file; the controller calls :meth:`Recorder.record` at the end of
every tick and the runner :meth:`Recorder.close` once. ``record`` only copies numbers into numpy
buffers (a ``rec.log`` per value would cost ~30 µs each); once per simulated second and at close
the buffers go to rerun as Arrow record batches, one per set of rows sharing their ticks (rerun
splits them into one chunk per entity). Run with or without the panel, every run writes one.

Timelines: ``sim_time`` (duration) is the tick's time, i.e. the time of the observation the
tick acted on and of the FSM events it emitted (mc_rtc's ``t``: the first row is t = 0);
``tick`` (sequence) is the tick index. After the panel's Reset (a new controller on the same
recorder) both continue from the last tick, and ``/fsm/events`` says "reset". Units are SI
unless the name says otherwise.

Entity layout (``<s>`` a robot surface, ``<task>`` a solver task; leaves ``x/y/z`` are one
scalar entity each, "channels" one multi-line scalar entity with ``SeriesLines`` names)::

    /meta/run                      static JSON text: scenario, robot, control mode, backend, dt,
                                   joint names, surfaces (body, size, sole half extents),
                                   initial contacts (friction), metrics settings
    /meta/scenario                 static: the scenario YAML as written
    /meta/summary                  static JSON text: the run summary, written at close
    /joints/q, /joints/v           measured joint positions [rad] / velocities [rad/s], channels
                                   named by joint, pinocchio order (mc_rtc qIn / alphaIn)
    /joints/q_cmd, /joints/v_cmd   the QP command ctl.q / ctl.v sent to the servos (qOut / alphaOut)
    /joints/tau                    measured joint torques [N.m] (when the observer has them)
    /joints/tau_qp                 the QP's joint torques [N.m] (tauOut)
    /base/measured/{x,y,z}         floating base position [m]; .../{roll,pitch,yaw} [rad] (ZYX)
    /base/control/...              the same for the control (QP) robot
    /com/measured/{x,y,z}          CoM of the observed robot [m]
    /com/control/{x,y,z}           CoM of the control robot used by this tick's QP [m]
    /com/velocity/{x,y,z}          measured CoM velocity [m/s]
    /com/reference/{x,y,z}         ctl.com_reference [m], while a state sets one
    /com/error/{x,y,z}             measured − reference [m]
    /com/error/norm_xy             horizontal norm [m] (the summary's com_error)
    /tasks/<task>/{eval,speed,weight,stiffness}   every task in ctl.solver.tasks
    /contacts/<s>/force/{x,y,z}    measured wrench [N] on the robot, surface frame (any surface
    /contacts/<s>/moment/{x,y,z}   with a sensor) [N.m], about the surface origin
    /contacts/<s>/cop/{x,y}        CoP in the surface frame [m]   (contacts in the contact set)
    /contacts/<s>/cop_margin       distance of the CoP to the sole edge [m] (negative: outside/lifted)
    /contacts/<s>/friction_ratio   |f_t| / f_n; NaN (a gap) while lifted
    /contacts/<s>/cop/limits/{x_min,x_max,y_min,y_max}   the sole limits [m], two-point lines
    /contacts/<s>/qp/force/{x,y,z}, /qp/moment/{x,y,z}    the QP's contact wrench (surface frame)
    /contacts/<s>/qp/normal_force_error                   measured − QP normal force [N]
    /contacts/<s>/reference/force/{x,y,z}, .../moment/{x,y,z}  the balance state's reference
                                   wrench (``balance/<s>/force_ref``), turned into the surface frame
    /contacts/<s>/normal_force_error   measured − reference normal force [N] (while published)
    /qp/success, /qp/failures      this tick's QP status (1/0) and the failure count
    /perf/{qp_ms,sim_ms,tick_ms,record_ms}   timings [ms] (tick and record: the previous tick's)
    /pushes                        text log, one WARN entry per push (panel or scripted)
    /pushes/force/{x,y,z}          sum of the forces of the pushes acting at the tick [N]
    /fsm/state                     text log: one entry per state start ("Stand", nested "Meta/Sub")
    /fsm/events                    text log: every FSM event (start, completed, teardown, contacts, ...)
    /panel                         text log: every panel action
    /messages                      text log: ctl.message() entries
    /<key>                         any other ctl.signals entry (``com_error`` and ``contact/<s>``
                                   are the rows above): numbers → one scalar, 2- and
                                   3-vectors → x/y(/z) leaves, other arrays → channels, dicts
                                   flattened (``/balance/x``, ``/balance/u``, ``/balance/<s>/force/x``)
    /world                         3D, z up: /world/robot/base (Transform3D, measured),
                                   /world/robot/skeleton and /world/control/skeleton (joint-to-joint
                                   segments), /world/robot/surfaces (sole and palm rectangles),
                                   /world/com, /world/com_reference; the 3D entries at ``pose_rate``
"""

from __future__ import annotations

import json
import math
import time as _time
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb

from fsm_balance.log.reader import LogError
from fsm_balance.solver.task import Task

LAYOUT_VERSION = 1
SIM_TIME = "sim_time"  # duration timeline [s]
TICK = "tick"  # sequence timeline
_XYZ = ("x", "y", "z")
_LEVELS = {"debug": rr.TextLogLevel.DEBUG, "info": rr.TextLogLevel.INFO, "success": rr.TextLogLevel.INFO,
           "warning": rr.TextLogLevel.WARN, "warn": rr.TextLogLevel.WARN, "error": rr.TextLogLevel.ERROR,
           "critical": rr.TextLogLevel.CRITICAL}


def entity(*parts: str) -> str:
    """An entity path from raw name parts (escaped: names may hold any character)."""
    return "/" + "/".join(rr.escape_entity_path_part(str(p)) for p in parts)


def _key_parts(key: str) -> list[str]:
    """A signal key ``a/b/c`` as entity path parts."""
    return [p for p in key.split("/") if p]


def rpy_from_quaternion(q: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) [rad], ZYX (R = Rz Ry Rx as pinocchio's rpy), from a quaternion xyzw."""
    x, y, z, w = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


_F32 = pa.field("item", pa.float32(), nullable=False)
_VEC3 = pa.list_(_F32, 3)
_POINT = pa.field("item", _VEC3, nullable=False)
# kind -> (archetype, [(component, component type)]) of the columns a block sends
_COMPONENTS = {
    "scalars": ("Scalars", [("Scalars:scalars", "Scalar")]),
    "transform": ("Transform3D", [("Transform3D:translation", "Translation3D"), ("Transform3D:quaternion", "RotationQuat")]),
    "points": ("Points3D", [("Points3D:positions", "Position3D")]),
    "strips": ("LineStrips3D", [("LineStrips3D:strips", "LineStrip3D")]),
}
_INDEX_FIELDS = [
    pa.field(SIM_TIME, pa.duration("ns"), metadata={"rerun:kind": "index", "rerun:index_name": SIM_TIME}),
    pa.field(TICK, pa.int64(), metadata={"rerun:kind": "index", "rerun:index_name": TICK}),
]


def _offsets(n: int, k: int) -> pa.Array:
    return pa.array(np.arange(n + 1, dtype=np.int32) * k)


def _vectors(values: np.ndarray, size: int) -> pa.Array:
    """(m, size) floats as m fixed-size float32 lists (rerun's Vec3D/Quaternion layout)."""
    flat = pa.array(np.ascontiguousarray(values, dtype=np.float32).ravel())
    return pa.FixedSizeListArray.from_arrays(flat, type=pa.list_(_F32, size))


class _Block:
    """Rows of values sampled on the same ticks, sent as Arrow columns at each flush.

    ``kind``: ``scalars`` (scalar entities, entity i taking ``widths[i]`` consecutive columns:
    1 for a plain scalar, k for a k-line entity), ``transform`` (translation + quaternion xyzw), ``points`` (k 3D points per row) or
    ``strips`` (``shape`` = (strips, points per strip) 3D line strips per row).
    """

    __slots__ = ("kind", "paths", "widths", "shape", "t", "tick", "rows", "n", "_meta")

    def __init__(self, kind: str, paths: list[str], width: int, capacity: int, shape: tuple[int, int] = (0, 0),
                 widths: list[int] | None = None) -> None:
        self.kind = kind
        self.paths = paths
        self.widths = widths or []
        self.shape = shape
        self.t = np.empty(capacity)  # [s]
        self.tick = np.empty(capacity, dtype=np.int64)
        self.rows = np.empty((capacity, width))
        self.n = 0
        archetype, components = _COMPONENTS[kind]
        pairs = [(path, components[0]) for path in paths] if kind == "scalars" else [(paths[0], c) for c in components]
        self._meta = [(f"{path}:{comp}", {"rerun:kind": "data", "rerun:entity_path": path, "rerun:component": comp,
                                          "rerun:archetype": f"rerun.archetypes.{archetype}", "rerun:component_type": f"rerun.components.{ctype}"})
                      for path, (comp, ctype) in pairs]

    def row(self, t: float, tick: int) -> np.ndarray:
        """The next row to fill (a view into the buffer)."""
        n = self.n
        if n == self.t.shape[0]:
            self._grow()
        self.t[n] = t
        self.tick[n] = tick
        self.n = n + 1
        return self.rows[n]

    def renew(self) -> None:
        """Fresh buffers after a flush: Arrow may share the sent ones (zero-copy) while rerun's
        batcher thread still encodes them, so they must not be overwritten."""
        cap = self.t.shape[0]
        self.t = np.empty(cap)
        self.tick = np.empty(cap, dtype=np.int64)
        self.rows = np.empty((cap, self.rows.shape[1]))
        self.n = 0

    def _grow(self) -> None:
        cap = 2 * self.t.shape[0]
        self.t = np.resize(self.t, cap)
        self.tick = np.resize(self.tick, cap)
        self.rows = np.resize(self.rows, (cap, self.rows.shape[1]))

    def columns(self) -> list[tuple[pa.Field, pa.Array]]:
        """The buffered rows as rerun component columns (one per entity and component)."""
        n = self.n
        rows = self.rows[:n]
        if self.kind == "scalars":
            flat = pa.array(np.ascontiguousarray(rows.T).ravel())  # one conversion, then slices
            arrays = []
            o = 0
            for w in self.widths:
                if w == 1:
                    arrays.append(flat.slice(o * n, n))
                else:
                    arrays.append(pa.ListArray.from_arrays(_offsets(n, w), pa.array(np.ascontiguousarray(rows[:, o:o + w]).ravel())))
                o += w
        elif self.kind == "transform":
            arrays = [pa.ListArray.from_arrays(_offsets(n, 1), _vectors(rows[:, :3], 3)),
                      pa.ListArray.from_arrays(_offsets(n, 1), _vectors(rows[:, 3:7], 4))]
        elif self.kind == "points":
            k = rows.shape[1] // 3
            arrays = [pa.ListArray.from_arrays(_offsets(n, k), _vectors(rows.reshape(n * k, 3), 3))]
        else:
            m, p = self.shape
            strips = pa.ListArray.from_arrays(_offsets(n * m, p), _vectors(rows.reshape(n * m * p, 3), 3), type=pa.list_(_POINT))
            arrays = [pa.ListArray.from_arrays(_offsets(n, m), strips)]
        return [(pa.field(name, arr.type, metadata=meta), arr) for (name, meta), arr in zip(self._meta, arrays)]


def _send(rec: rr.RecordingStream, blocks: list[_Block]) -> None:
    """Send the buffered rows of ``blocks`` as one Arrow record batch per distinct time index.

    rerun splits a batch into one chunk per entity; a ``send_columns`` per entity would cost
    ~100 µs each and its 3D archetype builders loop in Python.
    """
    groups: list[tuple[_Block, list[_Block]]] = []
    for blk in blocks:
        if blk.n == 0 or not blk.paths or blk.rows.shape[1] == 0:  # nothing, or an empty set (no tasks, no contacts)
            blk.n = 0
            continue
        for ref, members in groups:
            if ref.n == blk.n and np.array_equal(ref.tick[:ref.n], blk.tick[:blk.n]):
                members.append(blk)
                break
        else:
            groups.append((blk, [blk]))
    for ref, members in groups:
        n = ref.n
        fields = list(_INDEX_FIELDS)
        arrays = [pa.array(np.round(ref.t[:n] * 1e9).astype(np.int64), type=pa.duration("ns")), pa.array(ref.tick[:n])]
        for blk in members:
            for field, arr in blk.columns():
                fields.append(field)
                arrays.append(arr)
        rec.send_record_batch(pa.RecordBatch.from_arrays(arrays, schema=pa.schema(fields)))
        for blk in members:
            blk.renew()


class Recorder:
    """Writes one run to ``path`` (.rrd); see the module docstring for the entity layout."""

    def __init__(self, path: Path, *, flush_period: float = 1.0, pose_rate: float = 25.0) -> None:
        """``flush_period`` [s simulated] between column flushes; ``pose_rate`` [Hz] of the 3D skeletons."""
        if not (flush_period > 0.0 and pose_rate > 0.0):
            raise LogError(f"Recorder: flush_period and pose_rate must be > 0, got {flush_period} and {pose_rate}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.flush_period = float(flush_period)
        self.pose_rate = float(pose_rate)
        self.rec = rr.RecordingStream("fsm_balance", recording_id=f"{self.path.stem}-{uuid.uuid4().hex[:8]}")
        self.rec.save(self.path)
        self.calls = 0
        self.record_seconds = 0.0  # [s] wall time spent in record(), flushes included
        self.record_max = 0.0  # [s] slowest record() call
        self._blocks: dict[Any, _Block] = {}
        self._started = False
        self._closed = False
        self._event_index = 0
        self._message_index = 0
        self._last_record_ms = float("nan")
        self._t_first: float | None = None
        self._t_last = 0.0  # [s] last logged sim_time
        self._tick_last = -1
        self._ctl: Any = None  # the controller being logged (the panel's Reset makes a new one)
        self._t_offset = 0.0  # [s] sim_time of the current controller's t = 0
        self._tick_offset = 0
        self._wall0 = 0.0

    # -- start ---------------------------------------------------------------------------------
    def _start(self, ctl: Any) -> None:
        self._started = True
        self._wall0 = _time.perf_counter()
        self._capacity = max(1, int(round(self.flush_period / ctl.dt)))
        self._pose_every = max(1, int(round(1.0 / (self.pose_rate * ctl.dt))))
        rec = self.rec
        rec.send_recording_name(Path(str(ctl.scenario.path)).stem)
        rec.log("/meta/run", rr.TextDocument(json.dumps(self._metadata(ctl), indent=2, default=float), media_type=rr.MediaType.TEXT), static=True)
        try:
            rec.log("/meta/scenario", rr.TextDocument(Path(ctl.scenario.path).read_text(), media_type=rr.MediaType.TEXT), static=True)
        except OSError:
            pass
        joints = list(ctl.real.joint_names)
        self._nj = len(joints)
        self._has_tau = ctl.observation.tau is not None
        names = ["q", "v", "q_cmd", "v_cmd", "tau_qp"] + (["tau"] if self._has_tau else [])
        self._joints = self._channels([entity("joints", n) for n in names], joints)
        self._core = self._leaves(
            [entity("base", which, c) for which in ("measured", "control") for c in (*_XYZ, "roll", "pitch", "yaw")]
            + [entity("com", which, c) for which in ("measured", "control", "velocity") for c in _XYZ]
            + [entity("qp", "success"), entity("qp", "failures")]
            + [entity("perf", n) for n in ("qp_ms", "sim_ms", "tick_ms", "record_ms")]
            + [entity("pushes", "force", c) for c in _XYZ])
        self._base_tf = self._block("transform", ["/world/robot/base"], 7)
        self._com_point = self._block("points", ["/world/com"], 3)
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("/world/robot/base", rr.TransformAxes3D(axis_length=0.2), static=True)
        rec.log("/world/com", rr.Points3D.from_fields(colors=[[230, 60, 60]], radii=[0.02]), static=True)
        rec.log("/world/com_reference", rr.Points3D.from_fields(colors=[[40, 180, 80]], radii=[0.015]), static=True)
        model_of = {"robot": ctl.real, "control": ctl.robot}
        self._segments = {which: self._skeleton_segments(model) for which, model in model_of.items()}
        self._points: dict[str, np.ndarray] = {}  # joint origins [m], world, scratch
        for which, color in (("robot", [70, 110, 200]), ("control", [240, 150, 40, 140])):
            n_seg = len(self._segments[which][0]) + len(self._segments[which][2])
            self._points[which] = np.zeros((model_of[which].model.njoints, 3))
            self._blocks[("skeleton", which)] = self._block("strips", [f"/world/{which}/skeleton"], n_seg * 6, shape=(n_seg, 2))
            rec.log(f"/world/{which}/skeleton", rr.LineStrips3D.from_fields(colors=[color], radii=[0.008]), static=True)
        self._surfaces = {name: s.corners() for name, s in ctl.module.surfaces.items() if ctl.real.has_frame(name)}
        self._surface_block = self._block("strips", ["/world/robot/surfaces"], len(self._surfaces) * 15, shape=(len(self._surfaces), 5))
        rec.log("/world/robot/surfaces", rr.LineStrips3D.from_fields(colors=[[40, 160, 90]], radii=[0.004],
                                                                      labels=list(self._surfaces)), static=True)
        rec.send_blueprint(self._blueprint(ctl))

    def _attach(self, ctl: Any) -> None:
        """Follow a new controller. After the panel's Reset the runner builds a new one on the same
        recorder: its clock restarts at 0, so the log's timelines continue from the last tick."""
        if self._ctl is not None:
            self._t_offset = self._t_last + self._ctl.dt
            self._tick_offset = self._tick_last + 1
            self._event_index = 0
            self._message_index = 0
            self._text("/fsm/events", self._t_offset, self._tick_offset, "reset: the scenario restarts (panel)", rr.TextLogLevel.WARN)
        self._ctl = ctl

    def _metadata(self, ctl: Any) -> dict[str, Any]:
        cfg = ctl.config
        return {
            "layout_version": LAYOUT_VERSION,
            "scenario": str(ctl.scenario.path),
            "overrides": list(ctl.scenario.overrides),
            "robot": ctl.module.name,
            "control_mode": ctl.control_mode,
            "backend": cfg.solver.backend,
            "dt": ctl.dt,
            "sim_timestep": cfg.simulation.timestep,
            "started": _time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "joints": list(ctl.real.joint_names),
            "surfaces": {name: {"body": s.body, "size": list(s.size), "half_extents": list(s.half_extents)}
                         for name, s in ctl.module.surfaces.items()},
            "contacts": [{"robot_surface": c.robot_surface, "env_surface": c.env_surface, "friction": c.friction}
                         for c in ctl.contacts.values()],
            "metrics": {"settle_time": ctl.metrics.settle_time, "min_normal_force": ctl.metrics.min_normal_force},
            "main_fsm": ctl.executor.name,
        }

    def _blueprint(self, ctl: Any) -> rrb.Blueprint:
        contacts = [c.robot_surface for c in ctl.contacts.values()]
        return rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.Spatial3DView(origin="/world", name="robot"),
                    rrb.TextLogView(origin="/", contents=["+ /fsm/**", "+ /pushes", "+ /panel", "+ /messages"], name="events"),
                    row_shares=[3, 1],
                ),
                rrb.Vertical(
                    rrb.TimeSeriesView(origin="/com/error", name="CoM error [m]"),
                    rrb.TimeSeriesView(origin="/contacts", contents=[f"+ /contacts/{s}/cop/**" for s in contacts], name="CoP [m]"),
                    rrb.TimeSeriesView(origin="/contacts", contents=[f"+ /contacts/{s}/force/z" for s in contacts], name="normal force [N]"),
                    rrb.TimeSeriesView(origin="/pushes/force", name="pushes [N]"),
                ),
                column_shares=[2, 3],
            ),
            rrb.TimePanel(timeline=SIM_TIME),
        )

    @staticmethod
    def _skeleton_segments(model: Any) -> tuple[np.ndarray, np.ndarray, list[tuple[int, int]], list[int]]:
        """A stick figure: (start joints, end joints) of the segments, (joint, surface frame) end
        segments, and the joints whose origins are read. Joints at their parent's origin (hip,
        ankle, wrist chains) are merged into it: half as many placements to read per pose."""
        pin_model = model.model
        parents = list(pin_model.parents)

        def distinct(j: int) -> bool:
            return float(np.linalg.norm(pin_model.jointPlacements[j].translation)) > 1e-9

        def anchor(j: int) -> int:
            while j > 1 and not distinct(j):
                j = parents[j]
            return j

        kept = [j for j in range(2, pin_model.njoints) if distinct(j)]
        ends = [(anchor(pin_model.frames[model.frame_id(name)].parentJoint), model.frame_id(name))
                for name in model.module.surfaces if model.has_frame(name)]
        starts = np.array([anchor(parents[j]) for j in kept], dtype=int)
        read = sorted({1, *kept, *(j for j, _ in ends)})
        return starts, np.array(kept, dtype=int), ends, read

    # -- blocks -------------------------------------------------------------------------------
    def _block(self, kind: str, paths: list[str], width: int, shape: tuple[int, int] = (0, 0)) -> _Block:
        return _Block(kind, paths, width, self._capacity, shape)

    def _scalars(self, paths: list[str], widths: list[int]) -> _Block:
        return _Block("scalars", paths, sum(widths), self._capacity, widths=widths)

    def _leaves(self, paths: list[str]) -> _Block:
        """One scalar entity per path."""
        return self._scalars(paths, [1] * len(paths))

    def _channels(self, paths: list[str], names: list[str]) -> _Block:
        """Multi-line scalar entities ``paths``, each with one line per name."""
        for path in paths:
            self.rec.log(path, rr.SeriesLines(names=names), static=True)
        return self._scalars(paths, [len(names)] * len(paths))

    def _keyed(self, key: Any, make: Any) -> _Block:
        blk = self._blocks.get(key)
        if blk is None:
            blk = self._blocks[key] = make()
        return blk

    # -- per tick ------------------------------------------------------------------------------
    def record(self, ctl: Any) -> None:
        """Buffer this tick (called by the controller after the physics step)."""
        if self._closed:
            return
        start = _time.perf_counter()
        if not self._started:
            self._start(ctl)
        obs = ctl.observation
        if ctl is not self._ctl:
            self._attach(ctl)
        t = self._t_offset + float(obs.time)  # [s] the tick's time (its observation)
        tick = self._tick_offset + ctl.ticks - 1
        if self._t_first is None:
            self._t_first = t
        self._t_last = t
        self._tick_last = tick
        self._events(ctl, tick, t)
        q, v, cq = obs.q, obs.v, ctl.q
        result = ctl.solver.last
        nj = self._nj
        r = self._joints.row(t, tick)
        r[0:nj] = q[7:]
        r[nj:2 * nj] = v[6:]
        r[2 * nj:3 * nj] = cq[7:]
        r[3 * nj:4 * nj] = ctl.v[6:]
        r[4 * nj:5 * nj] = result.tau
        if self._has_tau:
            r[5 * nj:6 * nj] = obs.tau if obs.tau is not None else math.nan
        com = ctl.real.com()
        r = self._core.row(t, tick)
        r[0:3] = q[0:3]
        r[3:6] = rpy_from_quaternion(q[3:7])
        r[6:9] = cq[0:3]
        r[9:12] = rpy_from_quaternion(cq[3:7])
        r[12:15] = com
        r[15:18] = ctl.robot.com()
        r[18:21] = ctl.real.com_velocity()
        r[21] = 1.0 if result.success else 0.0
        r[22] = ctl.qp_failures
        metrics = ctl.metrics
        r[23] = metrics.qp_ms[-1] if metrics.qp_ms else math.nan
        r[24] = metrics.sim_ms[-1] if metrics.sim_ms else math.nan
        r[25] = metrics.tick_ms[-1] if metrics.tick_ms else math.nan
        r[26] = self._last_record_ms
        self._push_force(ctl, float(obs.time), r[27:30])
        ref = ctl.com_reference
        if ref is not None:
            r = self._keyed("com_ref", lambda: self._leaves([entity("com", w, c) for w in ("reference", "error") for c in _XYZ])).row(t, tick)
            r[0:3] = ref
            r[3:6] = com - ref
        signals = ctl.signals
        err = signals.get("com_error")
        if err is not None:
            self._keyed("com_norm", lambda: self._leaves([entity("com", "error", "norm_xy")])).row(t, tick)[0] = err
        tasks = ctl.solver.tasks
        names = tuple(task.name for task in tasks)
        r = self._keyed(("tasks", names), lambda: self._leaves([entity("tasks", n, c) for n in names for c in ("eval", "speed", "weight", "stiffness")])).row(t, tick)
        for i, task in enumerate(tasks):
            r[4 * i], r[4 * i + 1] = _eval_speed(task)
            r[4 * i + 2] = task.weight
            r[4 * i + 3] = task.stiffness
        wrenches = obs.wrenches
        sensors = tuple(wrenches)
        r = self._keyed(("wrench", sensors), lambda: self._leaves([entity("contacts", s, w, c) for s in sensors for w in ("force", "moment") for c in _XYZ])).row(t, tick)
        for i, (f, m) in enumerate(wrenches.values()):
            r[6 * i:6 * i + 3] = f
            r[6 * i + 3:6 * i + 6] = m
        qp = result.wrenches
        surfaces = tuple(qp)
        r = self._keyed(("qp", surfaces), lambda: self._leaves([entity("contacts", s, "qp", w, c) for s in surfaces for w in ("force", "moment") for c in _XYZ]
                                                               + [entity("contacts", s, "qp", "normal_force_error") for s in surfaces])).row(t, tick)
        for i, (s, w) in enumerate(qp.items()):
            r[6 * i:6 * i + 6] = w
            meas = wrenches.get(s)
            r[6 * len(surfaces) + i] = meas[0][2] - w[2] if meas is not None else math.nan
        stats: list[tuple[str, dict[str, float]]] = []
        references: list[str] = []
        layout: list[tuple[str, int]] = []  # the tick's 1-D numeric array signals, in one row
        arrays: list[np.ndarray] = []
        for key, value in signals.items():
            if key == "com_error":
                continue
            if key.startswith("contact/") and isinstance(value, dict):
                stats.append((key[8:], value))
                continue
            if key.endswith("/force_ref") and key.startswith("balance/"):
                references.append(key[8:-10])
            if type(value) is np.ndarray and value.ndim == 1 and value.shape[0] > 0 and value.dtype.kind in "fiub":
                layout.append((key, value.shape[0]))
                arrays.append(value)
            else:
                self._signal(key, value, t, tick)
        if arrays:
            key = ("signals", tuple(layout))
            blk = self._blocks.get(key)
            if blk is None:
                blk = self._blocks[key] = self._signal_block(layout)
            blk.row(t, tick)[:] = np.concatenate(arrays)
        if stats:
            self._contacts(stats, t, tick)
        if references:
            self._references(ctl, references, signals, t, tick)
        self._poses(ctl, t, tick)
        if (tick + 1) % self._capacity == 0:
            self._flush()
        elapsed = _time.perf_counter() - start
        self.calls += 1
        self.record_seconds += elapsed
        self.record_max = max(self.record_max, elapsed)
        self._last_record_ms = elapsed * 1e3

    def _contacts(self, stats: list[tuple[str, dict[str, float]]], t: float, tick: int) -> None:
        """CoP, margin and friction ratio of the contacts (the controller's ``contact/<s>`` signals)."""
        surfaces = tuple(s for s, _ in stats)
        r = self._keyed(("cop", surfaces), lambda: self._leaves(
            [entity("contacts", s, *leaf) for s in surfaces for leaf in (("cop", "x"), ("cop", "y"), ("cop_margin",), ("friction_ratio",))])).row(t, tick)
        for i, (_s, d) in enumerate(stats):
            r[4 * i] = d.get("cop_x", math.nan)
            r[4 * i + 1] = d.get("cop_y", math.nan)
            r[4 * i + 2] = d.get("cop_margin", math.nan)
            ratio = d.get("friction_ratio", math.nan)
            r[4 * i + 3] = ratio if math.isfinite(ratio) else math.nan

    def _references(self, ctl: Any, surfaces: list[str], signals: dict[str, Any], t: float, tick: int) -> None:
        """The balance state's reference wrenches (``balance/<s>/force_ref``, ``moment_ref``, world
        axes) in the surface frames, and the measured − reference normal forces."""
        wrenches = ctl.observation.wrenches
        surfaces = tuple(s for s in surfaces if s in wrenches)
        if not surfaces:
            return
        r = self._keyed(("reference", surfaces), lambda: self._leaves(
            [entity("contacts", s, "reference", w, c) for s in surfaces for w in ("force", "moment") for c in _XYZ]
            + [entity("contacts", s, "normal_force_error") for s in surfaces])).row(t, tick)
        n = len(surfaces)
        for i, s in enumerate(surfaces):
            Rt = ctl.real.frame_pose(s)[0].T
            r[6 * i:6 * i + 3] = Rt @ signals[f"balance/{s}/force_ref"]
            moment_ref = signals.get(f"balance/{s}/moment_ref")
            r[6 * i + 3:6 * i + 6] = Rt @ moment_ref if moment_ref is not None else math.nan
            r[6 * n + i] = wrenches[s][0][2] - r[6 * i + 2]

    def _signal_block(self, layout: list[tuple[str, int]]) -> _Block:
        """One block for a set of array signals (key, size): sizes 1–3 as scalar leaves, longer as a multi-line entity."""
        paths: list[str] = []
        widths: list[int] = []
        for key, size in layout:
            parts = _key_parts(key)
            if size == 1:
                paths.append(entity(*parts))
                widths.append(1)
            elif size <= 3:
                paths += [entity(*parts, c) for c in _XYZ[:size]]
                widths += [1] * size
            else:
                path = entity(*parts)
                self.rec.log(path, rr.SeriesLines(names=[str(i) for i in range(size)]), static=True)
                paths.append(path)
                widths.append(size)
        return self._scalars(paths, widths)

    def _signal(self, key: str, value: Any, t: float, tick: int) -> None:
        """Any other published value: numbers, arrays (flattened) and dicts of them; others are skipped."""
        if value is None or isinstance(value, str):
            return
        if isinstance(value, dict):
            for k, v in value.items():
                self._signal(f"{key}/{k}", v, t, tick)
            return
        if isinstance(value, (int, float, np.number, np.bool_)):
            arr = np.array([float(value)])
        else:
            try:
                arr = np.asarray(value, dtype=float).ravel()
            except (TypeError, ValueError):
                return
        size = arr.shape[0]
        if size == 0:
            return
        blk = self._blocks.get(("signal", key, size))
        if blk is None:
            blk = self._blocks[("signal", key, size)] = self._signal_block([(key, size)])
        blk.row(t, tick)[:] = arr

    def _push_force(self, ctl: Any, t: float, out: np.ndarray) -> None:
        """Sum of the forces [N] of the controller's pushes acting at its time ``t`` [s] into ``out``."""
        out[:] = 0.0
        for p in ctl.pushes:
            if p.time <= t + 1e-12 and t < p.time + p.duration - 1e-12:
                out += p.force

    def _poses(self, ctl: Any, t: float, tick: int) -> None:
        """Skeletons and surface rectangles in the world, each on its own tick of the ``pose_every``
        cycle (reading pinocchio's placements costs ~40 µs per robot)."""
        phase = tick % self._pose_every
        for k, (which, model) in enumerate((("robot", ctl.real), ("control", ctl.robot))):
            if phase != k * self._pose_every // 3:
                continue
            starts, ends_j, ends, read = self._segments[which]
            oMi, oMf = model.data.oMi, model.data.oMf
            pts = self._points[which]
            for j in read:
                pts[j] = oMi[j].translation
            r = self._blocks[("skeleton", which)].row(t, tick).reshape(-1, 2, 3)
            n = len(starts)
            r[:n, 0] = pts[starts]
            r[:n, 1] = pts[ends_j]
            for k_end, (j, fid) in enumerate(ends):
                r[n + k_end, 0] = pts[j]
                r[n + k_end, 1] = oMf[fid].translation
        if phase == 0:
            self._base_tf.row(t, tick)[:] = ctl.observation.q[0:7]
            self._com_point.row(t, tick)[:] = ctl.real.com()
            ref = ctl.com_reference
            if ref is not None:
                self._keyed("com_ref_point", lambda: self._block("points", ["/world/com_reference"], 3)).row(t, tick)[:] = ref
        if phase == 2 * self._pose_every // 3:
            r = self._surface_block.row(t, tick).reshape(-1, 5, 3)
            for k, (name, corners) in enumerate(self._surfaces.items()):
                R, p = ctl.real.frame_pose(name)
                world = corners @ R.T + p
                r[k, :4] = world
                r[k, 4] = world[0]

    # -- events --------------------------------------------------------------------------------
    def _events(self, ctl: Any, tick: int, t: float) -> None:
        """Text log entries for the FSM events and messages since the last tick (messages at ``t``)."""
        events = ctl.events
        while self._event_index < len(events):
            self._event(ctl, events[self._event_index], tick)
            self._event_index += 1
        messages = ctl.messages
        while self._message_index < len(messages):
            level, text = messages[self._message_index]
            self._text("/messages", t, tick, str(text), _LEVELS.get(str(level).lower(), rr.TextLogLevel.INFO))
            self._message_index += 1

    def _text(self, path: str, t: float, tick: int, text: str, level: str) -> None:
        self.rec.set_time(SIM_TIME, duration=t)
        self.rec.set_time(TICK, sequence=max(tick, 0))
        self.rec.log(path, rr.TextLog(text, level=level))

    def _event(self, ctl: Any, e: dict[str, Any], tick: int) -> None:
        kind = str(e.get("kind", "event"))
        t = self._t_offset + float(e.get("time", ctl.time))
        info = rr.TextLogLevel.INFO
        if kind in ("start", "completed", "finished", "teardown", "interrupted"):
            state = str(e.get("state"))
            fsm = e.get("fsm")
            name = state if fsm in (None, ctl.executor.name) else f"{fsm}/{state}"
            if kind == "start":
                self._text("/fsm/state", t, tick, name, info)
            output = f" → {e['output']}" if e.get("output") is not None else ""
            self._text("/fsm/events", t, tick, f"{kind} {name}{output}", info)
        elif kind in ("add_contact", "remove_contact"):
            verb = "add" if kind == "add_contact" else "remove"
            self._text("/fsm/events", t, tick, f"{verb} contact {e.get('robot_surface')}/{e.get('env_surface')}", info)
        elif kind == "push":
            force = np.asarray(e.get("force", (0.0, 0.0, 0.0)), dtype=float)
            duration = float(e.get("duration", 0.0))
            torque = np.asarray(e.get("torque", (0.0, 0.0, 0.0)), dtype=float)
            text = (f"push {e.get('body')}: force {_vec(force)} N, torque {_vec(torque)} N.m, "
                    f"{duration:.3f} s ({e.get('source', '?')})")
            self._text("/pushes", t, tick, text, rr.TextLogLevel.WARN)
        elif kind == "panel":
            rest = _kv({k: v for k, v in e.items() if k not in ("time", "kind", "command")})
            self._text("/panel", t, tick, f"{e.get('command')}{' ' + rest if rest else ''}", info)
        else:
            rest = _kv({k: v for k, v in e.items() if k not in ("time", "kind")})
            self._text("/fsm/events", t, tick, f"{kind}{' ' + rest if rest else ''}", info)

    # -- flush and close -----------------------------------------------------------------------
    def _flush(self) -> None:
        _send(self.rec, self._all_blocks())

    def _all_blocks(self) -> list[_Block]:
        fixed = [self._joints, self._core, self._base_tf, self._com_point, self._surface_block]
        return fixed + list(self._blocks.values())

    def _limits(self, ctl: Any) -> None:
        """Sole limits of every contact with CoP samples, as two-point lines over the run."""
        if self._t_first is None:
            return
        ts = np.array([self._t_first, self._t_last])
        index = [rr.TimeColumn(SIM_TIME, duration=ts)]
        contacts = sorted({s for key in self._blocks if isinstance(key, tuple) and key[0] == "cop" for s in key[1]})
        for s in contacts:
            surface = ctl.module.surfaces.get(s)
            if surface is None:
                continue
            hx, hy = surface.half_extents
            for name, value in (("x_min", -hx), ("x_max", hx), ("y_min", -hy), ("y_max", hy)):
                path = entity("contacts", s, "cop", "limits", name)
                self.rec.log(path, rr.SeriesLines(colors=[[128, 128, 128]], widths=[1.0]), static=True)
                self.rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=np.full(2, value)))

    def close(self, ctl: Any, summary: dict[str, Any] | None = None) -> None:
        """Flush everything, write the summary (``summary``, or the runner's summary of ``ctl``), close the file."""
        if self._closed:
            return
        if not self._started:
            self._start(ctl)
        if ctl is not self._ctl:
            self._attach(ctl)
        self._events(ctl, self._tick_offset + ctl.ticks - 1, self._t_last)
        self._flush()
        self._limits(ctl)
        if summary is None:
            summary = self._summary(ctl)
        self.rec.log("/meta/summary", rr.TextDocument(json.dumps(summary, indent=2, default=float), media_type=rr.MediaType.TEXT), static=True)
        self.rec.flush()
        self.rec.disconnect()
        self._closed = True

    def _summary(self, ctl: Any) -> dict[str, Any]:
        """The runner's summary JSON, with this recorder's wall time (ctl.metrics left as it was)."""
        from fsm_balance.control.summary import RunSummary

        saved = ctl.metrics.wall_time
        try:
            return RunSummary.of(ctl, _time.perf_counter() - self._wall0, self.path).to_json()
        finally:
            ctl.metrics.wall_time = saved

    @property
    def record_ms_mean(self) -> float:
        """Mean cost of record() [ms], flushes included."""
        return self.record_seconds / self.calls * 1e3 if self.calls else math.nan


def _eval_speed(task: Task) -> tuple[float, float]:
    """``(task.eval(), task.speed())``; the base class' norms computed without np.linalg.norm's
    overhead (~2 µs each: a tenth of the tick's log budget for five tasks)."""
    cls = type(task)
    ev = math.sqrt(float(np.dot(e, e))) if cls.eval is Task.eval and (e := task.error()) is not None else task.eval()
    sp = math.sqrt(float(np.dot(d, d))) if cls.speed is Task.speed and (d := task.error_dot()) is not None else task.speed()
    return ev, sp


def _vec(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def _kv(data: dict[str, Any]) -> str:
    return " ".join(f"{k}={v}" for k, v in data.items())
