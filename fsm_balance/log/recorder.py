"""The run log: a run into a rerun ``.rrd`` file, cheaply (the report's signals at every tick, the rest decimated).

``Recorder(path)`` opens the file; the controller calls :meth:`Recorder.record` at the end of
every tick and the runner :meth:`Recorder.close` once, with the run summary. ``record`` calls
the getters of whatever ``ctl.logger`` holds and copies the numbers into numpy rows
(:mod:`fsm_balance.log.entries`; a ``rec.log`` per value would cost ~30 µs each). Every
``flush_period`` (simulated) the buffers that hold a chunk's worth of rows (``flush_period /
dt``; a decimated series fills one in proportionally longer) become send jobs, one per entity,
handed to rerun's column API (``rr.send_columns``) a few per tick over the next half period, so
no tick pays for all of them; at close every row left is sent. Run with or without the panel,
every run writes one.

Rates (:mod:`fsm_balance.log.rates`, the scenario's ``log:`` section): the signals of ``fsm-balance
report`` at every tick, the other scalar entries at ``log.rate`` (25 Hz by default) unless they
set their own ``rate`` (the balance's LQR vectors: 5 Hz), the 3D view at ``log.pose_rate`` (25 Hz).

Timelines: ``sim_time`` (duration) is the tick's time, i.e. the time of the observation the
tick acted on and of the FSM events it emitted (mc_rtc's ``t``: the first row is t = 0);
``tick`` (sequence) is the tick index, on the text logs and the 3D view (the scalar series carry
``sim_time`` only: tick = sim_time / dt). After the panel's Reset (a new controller on the same
recorder) both continue from the last tick, and ``/fsm/events`` says "reset". Units are SI
unless the name says otherwise.

Entity layout, as :mod:`fsm_balance.log.reader` gives it back: every log entry ``a/b`` gives the
series ``/a/b/<label>`` (one per label) or ``/a/b`` (a scalar, or an unlabelled vector, one
multi-line series). In the file (:mod:`fsm_balance.log.entries`) an entry is one entity ``/a/b``
(its labels the viewer's line names), and the series kept at every tick are the named columns of
one entity, ``/full_rate`` (one row a tick for all). What the framework registers (``<s>`` a
robot surface, ``<task>`` a solver task)::

    /meta/run                      static JSON text: scenario, robot, control mode, backend, dt,
                                   joint names, surfaces (body, size, sole half extents),
                                   initial contacts (friction), metrics settings, the log's rates
    /meta/scenario                 static: the scenario YAML as written
    /meta/summary                  static JSON text: the run summary, written at close
    /joints/q, /joints/v           measured joint positions [rad] / velocities [rad/s], one line
                                   per joint, pinocchio order (mc_rtc qIn / alphaIn)
    /joints/q_cmd, /joints/v_cmd   the QP command ctl.q / ctl.v sent to the servos (qOut / alphaOut)
    /joints/tau                    measured joint torques [N.m] (when the observer has them)
    /joints/tau_qp                 the QP's joint torques [N.m] (tauOut)
    /full_rate                     in the file: the series below kept at every tick (the report's), named
    /base/measured/{x,y,z}         floating base position [m]; .../{roll,pitch,yaw} [rad] (ZYX)
    /base/control/...              the same for the control (QP) robot
    /com/measured/{x,y,z}          CoM of the observed robot [m]
    /com/control/{x,y,z}           CoM of the control robot used by this tick's QP [m]
    /com/velocity/{x,y,z}          measured CoM velocity [m/s]
    /com/reference/{x,y,z}         ctl.com_reference [m], while a state sets one
    /com/error/{x,y,z}             measured − reference [m]
    /com/error/norm_xy             horizontal norm [m] (the summary's com_error)
    /tasks/<task>/{eval,speed,weight,stiffness}   every task while it is in the solver
    /contacts/<s>/force/{x,y,z}    measured wrench [N] on the robot, surface frame (any surface
    /contacts/<s>/moment/{x,y,z}   with a sensor) [N.m], about the surface origin
    /contacts/<s>/cop/{x,y}        CoP in the surface frame [m]   (contacts in the contact set)
    /contacts/<s>/cop_margin       distance of the CoP to the sole edge [m] (negative: outside/lifted)
    /contacts/<s>/friction_ratio   |f_t| / f_n; NaN (a gap) while lifted
    /contacts/<s>/cop/limits/{x_min,x_max,y_min,y_max}   the sole limits [m], two-point lines
    /contacts/<s>/qp/force/{x,y,z}, /qp/moment/{x,y,z}    the QP's contact wrench (surface frame)
    /contacts/<s>/qp/normal_force_error                   measured − QP normal force [N]
    /contacts/<s>/reference/force/{x,y,z}, .../moment/{x,y,z}  a state's reference wrench
                                   (surface frame), when a state registers one
    /contacts/<s>/normal_force_error   measured − reference normal force [N] (with it)
    /qp/success, /qp/failures      this tick's QP status (1/0) and the failure count
    /perf/{qp_ms,sim_ms,tick_ms,record_ms}   timings [ms] (tick and record: the previous tick's)
    /pushes                        text log, one WARN entry per push (panel or scripted)
    /pushes/force/{x,y,z}          sum of the forces of the pushes acting at the tick [N]
    /fsm/state                     text log: one entry per state start ("Stand", nested "Meta/Sub")
    /fsm/events                    text log: every FSM event (start, completed, teardown, contacts, ...)
    /panel                         text log: every panel action
    /messages                      text log: ctl.message() entries
    /<name>                        any other entry a state, task or component registers
    /world                         3D, z up: /world/robot/base (Transform3D, measured),
                                   /world/robot/skeleton and /world/control/skeleton (joint-to-joint
                                   segments), /world/robot/surfaces (sole and palm rectangles),
                                   /world/com, /world/com_reference; the 3D entries at ``log.pose_rate``
"""

from __future__ import annotations

import json
import math
import time as _time
import uuid
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import rerun as rr

from fsm_balance.log.config import LogConfig
from fsm_balance.log.entries import SIM_TIME, EntryLog, Job, entity
from fsm_balance.log.events import TextLog
from fsm_balance.log.meta import blueprint, metadata
from fsm_balance.log.rates import Rates
from fsm_balance.log.reader import LogError
from fsm_balance.log.world import World

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller


class JsonSummary(Protocol):
    def to_json(self) -> Any: ...


class Recorder:
    """Writes one run to ``path`` (.rrd); see the module docstring for the entity layout."""

    def __init__(self, path: Path, *, flush_period: float = 5.0, config: LogConfig | None = None) -> None:
        """``flush_period`` [s simulated] between column flushes (a chunk: ``flush_period / dt``
        rows); ``config``: the rates (None: the ``log:`` section of the first controller's scenario)."""
        if not flush_period > 0.0:
            raise LogError(f"Recorder: flush_period must be > 0, got {flush_period}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.flush_period = float(flush_period)
        self.config = config
        self.rates: Rates | None = None  # set at the first tick (they need the control period)
        self.rec = rr.RecordingStream("fsm_balance", recording_id=f"{self.path.stem}-{uuid.uuid4().hex[:8]}")
        self.rec.save(self.path)
        self.calls = 0
        self.record_seconds = 0.0  # [s] wall time spent in record(), flushes included
        self.record_max = 0.0  # [s] slowest record() call
        self.last_record_ms = math.nan  # [ms] the previous record() (logged as /perf/record_ms)
        self._closed = False
        self._ctl: Controller | None = None  # the controller being logged (the panel's Reset makes a new one)
        self._t_first: float | None = None
        self._t_last = 0.0  # [s] last logged sim_time
        self._tick_last = -1
        self._t_offset = 0.0  # [s] sim_time of the current controller's t = 0
        self._tick_offset = 0
        self.capacity = 1  # [ticks] between flushes, and rows of a chunk (set at the first tick)
        self.entries: EntryLog | None = None
        self.world: World | None = None
        self.texts = TextLog(self.rec)
        self._jobs: deque[Job] = deque()  # rows of the last flush waiting to be sent
        self._jobs_per_tick = 1

    # -- start ---------------------------------------------------------------------------------
    def _start(self, ctl: Controller) -> None:
        self.capacity = max(1, int(round(self.flush_period / ctl.dt)))
        rec = self.rec
        rec.send_recording_name(Path(str(ctl.scenario.path)).stem)
        self.rates = Rates(self.config if self.config is not None else ctl.config.log, ctl.dt)
        rec.log("/meta/run", rr.TextDocument(json.dumps(metadata(ctl, self.rates), indent=2, default=float), media_type=rr.MediaType.TEXT), static=True)
        try:
            rec.log("/meta/scenario", rr.TextDocument(Path(ctl.scenario.path).read_text(), media_type=rr.MediaType.TEXT), static=True)
        except OSError:
            pass
        self.entries = EntryLog(self.rates, self.capacity)
        self.world = World(rec, ctl, self.capacity, self.rates.pose_every)
        rec.send_blueprint(blueprint(ctl))

    def _attach(self, ctl: Controller) -> None:
        """Follow a new controller. After the panel's Reset the runner builds a new one on the same
        recorder: its clock restarts at 0, so the log's timelines continue from the last tick."""
        if self._ctl is None:
            self._start(ctl)
        else:
            self._t_offset = self._t_last + self._ctl.dt
            self._tick_offset = self._tick_last + 1
            self.texts.restart(self._t_offset)
            self.texts.text("/fsm/events", self._t_offset, self._tick_offset, "reset: the scenario restarts (panel)", rr.TextLogLevel.WARN)
            self._ctl.logger.remove(self)
            self._parts()[1].attach(ctl)
        ctl.logger.add(self, "perf/record_ms", lambda: self.last_record_ms, unit="ms")
        self._ctl = ctl

    def _parts(self) -> tuple[EntryLog, World]:
        """The entry buffers and the 3D part, which exist once the first controller is attached."""
        if self.entries is None or self.world is None:
            raise LogError("Recorder: no controller attached yet (record() attaches the first one)")
        return self.entries, self.world

    # -- per tick ------------------------------------------------------------------------------
    def record(self, ctl: Controller) -> None:
        """Buffer this tick (called by the controller after the physics step)."""
        if self._closed:
            return
        start = _time.perf_counter()
        if ctl is not self._ctl:
            self._attach(ctl)
        entries, world = self._parts()
        t = self._t_offset + float(ctl.observation.time)  # [s] the tick's time (its observation)
        tick = self._tick_offset + ctl.ticks - 1
        if self._t_first is None:
            self._t_first = t
        self._t_last = t
        self._tick_last = tick
        self.texts.update(ctl, t, tick)
        entries.follow(ctl.logger)
        entries.sample(t, tick)
        world.sample(ctl, t, tick)
        if (tick + 1) % self.capacity == 0:
            self._flush()
        for _ in range(min(self._jobs_per_tick, len(self._jobs))):
            self._jobs.popleft()(self.rec)
        elapsed = _time.perf_counter() - start
        self.calls += 1
        self.record_seconds += elapsed
        self.record_max = max(self.record_max, elapsed)
        self.last_record_ms = elapsed * 1e3

    # -- flush and close -----------------------------------------------------------------------
    def _flush(self, every_row: bool = False) -> None:
        """The buffers that fill a chunk (all with ``every_row``) as send jobs, to be sent over the next half flush period."""
        entries, world = self._parts()
        self._jobs.extend(entries.take(every_row) + world.take(every_row))
        self._jobs_per_tick = -(-len(self._jobs) // max(1, self.capacity // 2))

    def _limits(self, ctl: Controller) -> None:
        """Sole limits of every contact with CoP samples, as two-point lines over the run."""
        if self._t_first is None or self.entries is None:
            return
        index = [rr.TimeColumn(SIM_TIME, duration=np.array([self._t_first, self._t_last]))]
        contacts = sorted({name.split("/")[1] for name in self.entries.names()
                           if name.startswith("contacts/") and name.endswith("/cop") and name.count("/") == 2})
        for s in contacts:
            surface = ctl.module.surfaces.get(s)
            if surface is None:
                continue
            hx, hy = surface.half_extents
            for name, value in (("x_min", -hx), ("x_max", hx), ("y_min", -hy), ("y_max", hy)):
                path = entity("contacts", s, "cop", "limits", name)
                self.rec.log(path, rr.SeriesLines(colors=[[128, 128, 128]], widths=[1.0]), static=True)
                self.rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=np.full(2, value)))

    def close(self, ctl: Controller, summary: Mapping[str, Any] | JsonSummary) -> None:
        """Flush everything, write ``summary`` (a mapping, or an object with ``to_json()``), close the file."""
        if self._closed:
            return
        if ctl is not self._ctl:
            self._attach(ctl)
        self.texts.update(ctl, self._t_last, self._tick_offset + ctl.ticks - 1)
        self._flush(every_row=True)
        while self._jobs:
            self._jobs.popleft()(self.rec)
        self._limits(ctl)
        self.rec.log("/meta/summary", rr.TextDocument(_summary_text(summary), media_type=rr.MediaType.TEXT), static=True)
        self.rec.flush()
        self.rec.disconnect()
        ctl.logger.remove(self)
        self._closed = True


def _summary_text(summary: Mapping[str, Any] | JsonSummary) -> str:
    """The summary as indented JSON text."""
    if isinstance(summary, Mapping):
        data: Any = dict(summary)
    else:
        data = summary.to_json()
        if isinstance(data, str):
            data = json.loads(data)
    return json.dumps(data, indent=2, default=float)
