"""The controller: one tick = observe → FSM → QP → command → physics → record.

This is the FSM host states see as ``ctl`` (DESIGN.md). Two robot models are kept, as in
mc_rtc: ``robot`` is the QP's control robot and ``real`` the observed one. In position mode
the control robot is integrated from the QP's accelerations (open loop, thesis fig. 3.7) and
its joint positions/velocities are the servo references; in torque mode the QP runs on the
observed state and the command is inverse dynamics plus the passivity term (eq. 3.21).

The panel never calls into the tick: it posts commands with :meth:`Controller.post`, which the
next tick drains first, so user actions are ordered and logged like scripted ones.
"""

from __future__ import annotations

import dataclasses
import logging
import queue
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from fsm_balance.balance.component import BalanceComponent
from fsm_balance.balance.component_selection import from_scenario
from fsm_balance.config.loader import Scenario
from fsm_balance.config.strict import NameContext, build
from fsm_balance.config.yaml_io import MarkedMap
from fsm_balance.control.log_entries import log_contact, log_core, log_sensor
from fsm_balance.control.metrics import ContactSample, Metrics
from fsm_balance.control.observer import GroundTruthObserver, Observation, Observer
from fsm_balance.control.summary import push_json
from fsm_balance.errors import ConfigError, UnknownNameError
from fsm_balance.faults.monitor import FaultMonitor
from fsm_balance.mechanics import GRAVITY_ACCELERATION
from fsm_balance.timing import PHYSICS_CALL, SOLVER_CALL
from fsm_balance.fsm.executor import Executor
from fsm_balance.fsm.host import FsmHost
from fsm_balance.fsm.state import ContactSpec
from fsm_balance.fsm.taskspec import TaskSpec
from fsm_balance.robot.model import RobotModel
from fsm_balance.sim.simulator import PushRecord, Simulator
from fsm_balance.solver.qp import QPSolver
from fsm_balance.solver.task import Task

log = logging.getLogger("fsm_balance.control")


@dataclass
class Command:
    """A user action queued by the panel: applied at the start of the next tick."""

    kind: str  # "push", "next", "force", "interrupt", "set_task", "callback", ...
    data: dict[str, Any]
    apply: Callable[[Controller], None]


def _typed_config(cls: type, fields: dict[str, Any]) -> Any:
    """``cls(**fields)`` with a mapping given for a dataclass-typed field built the same way."""
    hints = typing.get_type_hints(cls)
    kwargs = {k: _typed_config(hints[k], v) if isinstance(v, dict) and dataclasses.is_dataclass(hints.get(k)) else v
              for k, v in fields.items()}
    return cls(**kwargs)


class Controller(FsmHost):
    """Owns the models, the solver, the simulator and the FSM of one scenario run."""

    def __init__(self, scenario: Scenario, *, observer: Observer | None = None, recorder: Any = None) -> None:
        cfg = scenario.config
        super().__init__(cfg.timestep)
        self.scenario = scenario
        self.config = cfg
        self.module = scenario.module
        self.control_mode = cfg.simulation.control_mode
        self.substeps = int(round(cfg.timestep / cfg.simulation.timestep))
        self.robot = RobotModel(self.module)
        self.real = RobotModel(self.module)
        self.q = self.robot.standing_q()
        self.v = np.zeros(self.robot.nv)
        self.qdd = np.zeros(self.robot.nv)
        self.tau = np.zeros(self.robot.nv - 6)
        self.v_ref: np.ndarray | None = None  # α_r of eq. 3.21 (torque mode)
        self.robot.update(self.q, self.v)
        self.sim = Simulator(self.module, cfg.simulation, cfg.environment, list(cfg.perturbations), self.q)
        self.observer: Observer = observer or GroundTruthObserver()
        self.observation: Observation = self.observer.observe(self.sim.observe())
        self.faults = FaultMonitor.of(self)  # injected faults and their outcomes (fsm_balance/faults/monitor.py)
        self.real.update(self.observation.q, self.observation.v)
        self.metrics = Metrics(loaded_force=0.1 * self.real.mass * GRAVITY_ACCELERATION)
        self.com_reference: np.ndarray | None = None
        self.com_error: float | None = None  # [m] this tick's horizontal CoM error (None without a reference)
        self.contact_samples: dict[str, ContactSample] = {}  # this tick's contact metrics, by surface
        self.pushes: list[PushRecord] = []  # every push of the run, scripted or from the panel, in order
        self.qp_failures = 0
        self.solver = QPSolver(self.robot, cfg.solver, self.control_mode, cfg.timestep, self.sim.environment_surfaces,
                               logger=self.logger)
        log_core(self)
        for surface in self.observation.wrenches:
            log_sensor(self, surface)
        self.task_registry = scenario.task_registry
        posture = cfg.solver.posture
        self.posture_task = self.new_task("posture", "FSM_posture", {"weight": posture.weight, "stiffness": posture.stiffness, **({"damping": posture.damping} if posture.damping is not None else {})})
        self.solver.add_task(self.posture_task)
        self.contacts: dict[tuple[str, str], ContactSpec] = {}
        for c in cfg.contacts:
            self.add_contact(c)
        self.datastore: dict[str, Any] = {}
        self.recorder = recorder
        self.commands: queue.Queue[Command] = queue.Queue()
        self.ticks = 0
        self.status = "running"
        self.sim_fell = False  # fall or divergence reported by the simulator
        self.sim_status = ""
        self.fsm_done_time = float("inf")  # [s] when the main FSM completed
        self.summary_sections: dict[str, Any] = {}  # states add summary entries here
        self.tick_hooks: list[Callable[[Controller], None]] = []  # called at the end of every tick (panel snapshot, ...)
        self.executor = Executor(scenario.library, scenario.transitions, scenario.init, step_by_step=cfg.step_by_step,
                                 on_event=self.fsm_event)  # `configs:` overrides are merged in the library
        self.register_executor(self.executor)
        self.balance: BalanceComponent | None = from_scenario(self)  # the persistent balance (``balance:``), run after the FSM

    # -- services for states ---------------------------------------------------------------
    def new_task(self, type_name: str, name: str, raw: dict[str, Any]) -> Any:
        """A task of ``type_name`` from a plain config mapping (validated like YAML)."""
        if type_name not in self.task_registry:
            raise UnknownNameError("task type", type_name, self.task_registry.names())
        cls = self.task_registry.get(type_name)
        config = build(cls.Config, MarkedMap(raw), mark=MarkedMap().mark, path=name, ctx=self.scenario.ctx)
        return cls(name, config, self.robot, self)

    def task_of(self, type_name: str, name: str, **fields: Any) -> Task:
        """A task of ``type_name`` from its typed ``Config`` fields (Python names, typed values; a
        nested config as a keyword mapping of its own fields): no YAML re-parsing. The config's
        cross-field check (``__check__``) runs; single-field checks are the caller's (its own
        validated config)."""
        if type_name not in self.task_registry:
            raise UnknownNameError("task type", type_name, self.task_registry.names())
        cls = self.task_registry.get(type_name)
        config = _typed_config(cls.Config, fields)
        for field_name, message in getattr(config, "__check__", lambda: [])():
            raise ConfigError(message, path=f"{name}.{field_name}")
        return cls(name, config, self.robot, self)

    def make_task(self, name: str, spec: TaskSpec) -> Any:
        """A task from a YAML task spec (MetaTasks)."""
        return self.task_registry.get(spec.type)(name, spec.config, self.robot, self)

    def add_contact(self, contact: ContactSpec) -> None:
        if contact.key in self.contacts:
            return
        for other in self.contacts.values():  # the solver replaces a surface's contact: so do its log entries
            if other.robot_surface == contact.robot_surface:
                self.logger.remove(other)
        self.contacts[contact.key] = contact
        self.solver.add_contact(contact)
        log_contact(self, contact)
        self.fsm_event("add_contact", {"robot_surface": contact.robot_surface, "env_surface": contact.env_surface})

    def remove_contact(self, contact: ContactSpec) -> None:
        if contact.key not in self.contacts:
            return
        self.logger.remove(self.contacts.pop(contact.key))
        self.solver.remove_contact(contact)
        self.fsm_event("remove_contact", {"robot_surface": contact.robot_surface, "env_surface": contact.env_surface})

    def reset_postures(self) -> None:
        if self.config.reset_postures:
            self.posture_task.reset()

    def measured_wrench(self, surface: str) -> tuple[np.ndarray, np.ndarray] | None:
        return self.observation.wrenches.get(surface)

    # -- commands from the panel -----------------------------------------------------------
    def post(self, kind: str, apply: Callable[[Controller], None], **data: Any) -> None:
        self.commands.put(Command(kind, data, apply))

    def push(self, body: str, force: Any, torque: Any = (0.0, 0.0, 0.0), duration: float = 0.1, source: str = "panel") -> None:
        """Apply a push now (called inside the tick; the panel goes through :meth:`post`)."""
        self.sim.push(body, np.asarray(force, float), np.asarray(torque, float), float(duration))
        self._log_push(PushRecord(time=self.time, body=body, force=tuple(map(float, force)), torque=tuple(map(float, torque)),
                                  duration=float(duration), point=None, source=source))

    def _log_push(self, push: PushRecord) -> None:
        self.pushes.append(push)
        self.metrics.push_started(push.time)
        self.fsm_event("push", push_json(push))

    def _drain(self) -> None:
        while True:
            try:
                cmd = self.commands.get_nowait()
            except queue.Empty:
                return
            self.fsm_event("panel", {"command": cmd.kind, **cmd.data})
            try:
                cmd.apply(self)
            except Exception as exc:  # a bad panel action must not kill the loop
                log.error("panel command %s failed: %s", cmd.kind, exc)
                self.message("error", f"panel command {cmd.kind} failed: {exc}")

    # -- the tick -------------------------------------------------------------------------
    def tick(self) -> None:
        timer = self.metrics.timer
        timer.start()
        t_obs = self.time  # [s] the observation's time: metrics and logs are stamped with it
        self._drain()
        self._scripted_pushes()
        self.observation = self.observer.observe(self.faults.observe(self, self.sim.observe()))
        self.faults.check_observation(self)
        self.real.update(self.observation.q, self.observation.v)
        if self.control_mode == "torque":
            self.q, self.v = self.observation.q.copy(), self.observation.v.copy()
        self.robot.update(self.q, self.v)
        timer.mark("observe")
        self.executor.run(self, keep_state=True)
        if self.balance is not None:
            self.balance.run(self)
        timer.mark("fsm")
        SOLVER_CALL.lap()  # only this tick's solver calls count
        result = self.faults.solved(self, self.solver.solve())
        if result.success:
            self.qdd = result.qdd
            if result.tau is not None:
                self.tau = result.tau
        else:
            self.qp_failures += 1
        self.metrics.qp_ms.add(result.solve_time * 1e3)
        timer.mark("qp")
        timer.carve("qp", "solver", SOLVER_CALL.lap())
        if result.success:  # a failed QP holds the last command (FaultMonitor.solved bounds it)
            self._command(result)
        timer.mark("command")
        PHYSICS_CALL.lap()
        self.sim.step(self.substeps)
        timer.mark("step")
        timer.carve("step", "physics", PHYSICS_CALL.lap())
        self.metrics.sim_ms.add(timer.current("step") + timer.current("physics"))
        self.time += self.dt
        self.ticks += 1
        if self.executor.complete and self.fsm_done_time == float("inf"):
            self.fsm_done_time = self.time
        self._check_sim()
        self._record_metrics(t_obs)
        timer.mark("metrics")
        if self.recorder is not None:
            self.recorder.record(self)
        timer.mark("recorder")
        for hook in self.tick_hooks:
            hook(self)
        timer.mark("hooks")
        self.metrics.tick_ms.add(timer.end())

    def _command(self, result: Any) -> None:
        if self.control_mode == "position":
            self.v = self.v + self.qdd * self.dt
            self.q = pin.integrate(self.robot.model, self.q, self.v * self.dt)
            self.sim.set_joint_targets(self.q, self.v)
        else:
            self._integrate_reference_velocity()
            tau = self.solver.torque_command(self.q, self.v, self.qdd, result, self.v_ref)
            self.sim.set_joint_torques(tau)

    def _integrate_reference_velocity(self) -> None:
        """α_r of eq. 3.21: integrated from the QP's q̈, leaking towards the measured α with the
        solver's ``passivity_time_constant`` so an unmodelled motion (pads) cannot wind it up."""
        leak = self.config.solver.passivity_time_constant
        if self.v_ref is None or leak <= 0.0:
            self.v_ref = self.v + self.qdd * self.dt
            return
        self.v_ref = self.v_ref + self.qdd * self.dt
        self.v_ref += (self.v - self.v_ref) * min(1.0, self.dt / leak)

    def _check_sim(self) -> None:
        state = self.sim.health()
        if state.fell or state.diverged:
            self.sim_fell = True
            self.sim_status = state.message

    def summary_extra(self) -> dict[str, Any]:
        return dict(self.summary_sections)

    def _scripted_pushes(self) -> None:
        for p in self.sim.due_perturbations(self.time):
            self._log_push(PushRecord(time=self.time, body=p.body, force=tuple(p.force), torque=tuple(p.torque), duration=p.duration,
                                      point=None if p.point is None else tuple(p.point), source="script"))

    def _record_metrics(self, t: float) -> None:
        """This tick's CoM error and contact samples (logged by their entries), into the metrics."""
        self.com_error = self.metrics.record_com(t, self.real.com(), self.com_reference)
        self.contact_samples.clear()
        for contact in self.contacts.values():
            surface = contact.robot_surface
            w = self.observation.wrenches.get(surface)
            if w is None or surface not in self.module.surfaces:
                continue
            self.contact_samples[surface] = self.metrics.record_contact(t, surface, w[0], w[1], self.module.surfaces[surface].half_extents)

    # -- status ----------------------------------------------------------------------------
    @property
    def fsm_done(self) -> bool:
        return self.executor.complete

    def current_state(self) -> str:
        return self.executor.curr_state

    def next_state(self) -> bool:
        """The panel's "Next state" (StepByStep): trigger the waiting transition, innermost first."""
        for ex in reversed(self.executors):
            if ex.waiting:
                return ex.next()
        return self.executor.next()

    def force_transition(self, name: str) -> None:
        self.executor.force_transition(name)

    def interrupt(self) -> None:
        self.executor.interrupt()

    def state_names(self) -> list[str]:
        return self.scenario.library.names()

    def names(self) -> NameContext:
        return self.scenario.ctx
