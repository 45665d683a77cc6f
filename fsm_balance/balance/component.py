"""The persistent compliant balance (thesis fig. 3.7 / 5.2), like mc_rtc's stabilizer under every motion.

:class:`BalanceComponent` drives one :class:`~fsm_balance.balance.CompliantLaw` from the first tick
to the last: the controller calls :meth:`BalanceComponent.run` every tick after the FSM states ran
and before the QP (``balance: {state: <name>}`` in the scenario, :func:`from_scenario`). It owns

- its tasks: one ``contact_acceleration`` task per balanced contact (their kinematic contact rows
  released after the capture) and the CoM / base-orientation PD tasks of eq. 5.7–5.8;
- its telemetry (source = the component; removed by :meth:`stop`);
- the contact set: it follows the controller's (AddContact / RemoveContact), re-capturing the
  reference with the switch blend at every change;
- the CoM reference: a motion state's ``com`` task is handed to it (:meth:`follow_com`) instead
  of pulling the CoM in the QP. The law is evaluated on the observation seen from the moving
  reference (:mod:`~fsm_balance.balance.component_reference`) and re-linearised — the reduced
  model and gain re-captured around c*(t) with the switch blend — every ``relinearize_period``
  while the reference moves faster than ``moving_speed``, and once more at rest after it moved,
  computed off the tick in a worker thread and installed ``relinearize_latency`` later
  (:mod:`~.component_relinearize`). A capture
  for a new contact set stays in the tick (it cannot wait).

The ``CompliantBalance`` state owns one of these when the FSM uses it as a state; with the
persistent component running it only hands its config over.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from fsm_balance.balance.compliant_law import BalanceCommand, CompliantLaw, GainInfo
from fsm_balance.balance.component_relinearize import AfterMotion, Relinearization, install
from fsm_balance.balance.compliant_telemetry import register_telemetry
from fsm_balance.balance.component_config import CompliantBalanceConfig
from fsm_balance.balance.component_reference import (
    CoMTarget,
    MovingReference,
    around,
    balanced_wrenches,
    relative_observation,
    relative_reference,
    true_geometry,
    with_base_rotation,
)
from fsm_balance.balance.driving import CompositeInertia, observe, release, restore
from fsm_balance.balance.estimation import BalanceEstimation, approach_key, surface_samples
from fsm_balance.balance.estimation_telemetry import register_estimation, summarize
from fsm_balance.balance.observation import BalanceObservation
from fsm_balance.balance.predicted_wrench import PredictedWrenchLimits
from fsm_balance.balance.wrench_feedforward import ExternalWrench, WrenchFeedforward, equilibrium_rhs, touch_wrench
from fsm_balance.errors import ConfigError
from fsm_balance.solver.task import Task

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller


class BalanceComponent:
    """See the module docstring. ``name`` prefixes its tasks and names it on the panel."""

    def __init__(self, name: str, config: CompliantBalanceConfig, ctl: Controller) -> None:
        self.name = name
        self.config = config
        self.law = CompliantLaw(config, dt=ctl.dt, capture_at_once=ctl.control_mode == "torque",
                                half_extents={n: sf.half_extents for n, sf in ctl.module.surfaces.items()})
        self.points = {n: sf.point for n, sf in ctl.module.surfaces.items()}  # surface -> a point contact (no moment)
        self.estimation = BalanceEstimation(config.model.estimation) if config.model.estimate else None
        self.enabled = config.enabled
        self._rng = np.random.default_rng(0)
        self._inertia = CompositeInertia(ctl.real.model)
        pd = {k: {"weight": c.weight, "stiffness": c.stiffness, "damping": c.damping} for k, c in (("com", config.com_task), ("base", config.base_task))}
        self.com_task = ctl.task_of("com", f"{name}_com", **pd["com"])
        self.base_task = ctl.task_of("orientation", f"{name}_base", body=ctl.module.root_link, **pd["base"])
        self.tasks: list[Task] = []  # every task of this component now in the solver
        self.contact_tasks: dict[str, Any] = {}  # the balanced contacts' tasks
        self.frames: dict[str, Any] = {}  # every contact task made: the previous law's kinematics during a blend
        self.active: tuple[str, ...] = ()
        self.observation: BalanceObservation | None = None  # as seen from the moving reference
        self.command: BalanceCommand | None = None
        self.reference = MovingReference(ctl.robot.com())
        self.last_capture = -np.inf  # [s]
        self.gain_ms_max = 0.0  # [ms] slowest gain computation (in the tick or the worker's)
        self.tick_gain_ms_max = 0.0  # [ms] slowest gain computed inside the tick (first capture, contact changes)
        self.relinearizations = 0
        self.relin = Relinearization(config.relinearize_latency)
        self.after_motion = AfterMotion(self.law.rest)
        self.feedforward = WrenchFeedforward()  # the reference wrenches along c*(t) (wrench_feedforward.py)
        self._pending_b: np.ndarray | None = None  # the equilibrium a re-linearisation in the worker balances
        self.running = False
        self.externals: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # surface -> its free-air wrench (tare), world
        self._external_now: list[ExternalWrench] = []

    # -- lifecycle -------------------------------------------------------------------------------
    def start(self, ctl: Controller) -> None:
        for task in (self.com_task, self.base_task):
            self._add(ctl, task)
        self.running = True
        ctl.com_reference = ctl.real.com().copy()
        self._register(ctl)

    def stop(self, ctl: Controller) -> None:
        """Remove the tasks, the wrench rows and the telemetry; give the contacts back."""
        for task in list(self.tasks):
            ctl.solver.remove_task(task)
        self.tasks.clear()
        ctl.solver.remove_constraint(f"{self.name}_wrench")
        restore(ctl, self.active)
        ctl.logger.remove(self)
        ctl.gui.remove(self)
        self.relin.close()
        self.running = False

    def _add(self, ctl: Controller, task: Task) -> None:
        ctl.solver.add_task(task)
        self.tasks.append(task)

    def _remove(self, ctl: Controller, task: Task) -> None:
        ctl.solver.remove_task(task)
        self.tasks.remove(task)

    # -- references from the motion states -------------------------------------------------------
    def follow_com(self, task: CoMTarget) -> None:
        """A motion state's com task: its target becomes the balance's CoM reference."""
        self.reference.follow(task)

    def release_com(self, task: CoMTarget) -> None:
        self.reference.release(task)

    def configure(self, ctl: Controller, config: CompliantBalanceConfig) -> None:
        """A ``CompliantBalance`` state hands its config over: used from the next capture, now."""
        if config == self.config:
            return
        self.config = self.law.config = config
        self.enabled = config.enabled
        if self.law.captured:
            self.capture(ctl, self.observe(ctl))

    # -- the contact set -------------------------------------------------------------------------
    def wanted_contacts(self, ctl: Controller) -> tuple[str, ...]:
        current = [c.robot_surface for c in ctl.contacts.values()]
        return tuple(s for s in self.config.contacts if s in current) if self.config.contacts else tuple(current)

    def _sync_contacts(self, ctl: Controller) -> bool:
        """Follow the controller's contact set; True when it changed (a new reference is due)."""
        wanted = self.wanted_contacts(ctl)
        if wanted == self.active:
            return False
        for s in [s for s in self.active if s not in wanted]:
            self._remove(ctl, self.contact_tasks.pop(s))
        for s in [s for s in wanted if s not in self.active]:
            # a point contact (a quadruped's foot) has no commanded rotation: linear rows only
            rows = (1.0, 1.0, 1.0, 0.0, 0.0, 0.0) if ctl.module.surfaces[s].point else 1.0
            task = ctl.task_of("contact_acceleration", f"{self.name}_{s}", surface=s, weight=self.config.contact_weight,
                               dim_weight=rows)
            self.contact_tasks[s] = self.frames[s] = task
            self._add(ctl, task)
        restore(ctl, tuple(s for s in self.active if s not in wanted))
        self.active = wanted
        if ctl.control_mode == "torque":  # compliant feet move: no rigid kinematic rows in torque mode
            release(ctl, wanted)
        return True

    # -- observation -----------------------------------------------------------------------------
    def world_wrench(self, ctl: Controller, surface: str) -> tuple[np.ndarray, np.ndarray]:
        """Measured wrench on the robot at ``surface``, world axes (about the surface origin), noise added."""
        w = ctl.measured_wrench(surface)
        if w is None:
            raise ConfigError(f"{self.name}: surface '{surface}' has no force sensor; the balance needs one per contact")
        f, t = np.asarray(w[0], float), np.asarray(w[1], float)
        if ctl.module.surfaces[surface].point:  # a point transmits no moment: the sensor's reading is its offset
            t = np.zeros(3)
        if self.config.force_noise > 0:
            f = f + self._rng.normal(0.0, self.config.force_noise, 3)
        if self.config.torque_noise > 0:
            t = t + self._rng.normal(0.0, self.config.torque_noise, 3)
        R = ctl.real.frame_pose(surface)[0]
        return R @ f, R @ t

    def observe(self, ctl: Controller) -> BalanceObservation:
        """The law's observation, seen from the moving reference."""
        measured = self.config.contact_feedback == "measured" and ctl.control_mode == "position"
        obs = observe(ctl, self.frames, self.law.observed_surfaces(self.active), lambda s: self.world_wrench(ctl, s),
                      measured_kinematics=measured, base_frame=self.base_task.frame, inertia=self._inertia)
        return relative_observation(obs, self.reference.offset, self.reference.velocity)

    # -- captures --------------------------------------------------------------------------------
    def _geometry(self, obs: BalanceObservation, *, relinearize: bool) -> BalanceObservation:
        """What a capture linearises on: ``obs`` (relative to the moving reference) on the real
        geometry; with ``relinearize`` around the current reference CoM and base orientation
        (:func:`with_base_rotation`), the PD targets kept and
        the reference wrenches the current ones balanced at c*(t) (:func:`balanced_wrenches`):
        only the reduced model and the gain move with c*(t), the tracking and force errors are
        not forgotten."""
        offset = self.reference.offset
        geometry = true_geometry(obs, offset)
        if relinearize and self.law.feedback is not None and self.law.targets is not None:
            geometry = with_base_rotation(around(geometry, self.law.reference.com + offset), self.law.reference.base_rotation)
            R = geometry.base_rotation
            ref = self.law.feedback.reference_wrenches()
            surfaces = self.active
            forces, moments = balanced_wrenches(np.array([R @ geometry.contact(s).position for s in surfaces]),
                                                np.array([ref[s][0] for s in surfaces]), np.array([ref[s][1] for s in surfaces]),
                                                self._equilibrium(obs), [self.points[s] for s in surfaces])
            contacts = tuple(dataclasses.replace(geometry.contact(s), force=f, moment=t) for s, f, t in zip(surfaces, forces, moments))
            geometry = dataclasses.replace(geometry, contacts=contacts, plan_com=self.law.targets.com,
                                           plan_base_rotation=self.law.targets.base_rotation)
        return geometry

    def capture(self, ctl: Controller, obs: BalanceObservation) -> None:
        """Take ``obs`` (relative to the moving reference) as the reference of the balanced
        contacts and recompute the gain, in this tick."""
        self.relin.cancel()
        gain = self.law.capture(self._geometry(obs, relinearize=False), self.active)
        self.tick_gain_ms_max = max(self.tick_gain_ms_max, gain.ms)
        self.feedforward.captured(self._equilibrium(obs))
        feedback = self.law.feedback
        self.law.feedback = dataclasses.replace(feedback, reference=relative_reference(feedback.reference, self.reference.offset, obs.base_rotation))
        self.last_capture = obs.time
        self._captured(ctl, gain)

    def _captured(self, ctl: Controller, gain: GainInfo) -> None:
        """After a capture or an installed re-linearisation: targets, rows, events, telemetry."""
        self.gain_ms_max = max(self.gain_ms_max, gain.ms)
        self._hold_targets()
        release(ctl, self.active)
        c = self.config.constraints
        if c.any and not ctl.solver.has_constraint(f"{self.name}_wrench"):
            ctl.solver.add_constraint(PredictedWrenchLimits(
                f"{self.name}_wrench", self.law, c, measured_wrench=ctl.measured_wrench, observed=ctl.real,
                half_extents={s: ctl.module.surfaces[s].half_extents for s in ctl.module.surfaces}))
        ctl.fsm_event("balance_reference", {"state": self.name, "contacts": list(self.active), "gain_ms": gain.ms, "method": gain.method})
        ctl.summary_sections["balance"] = {"gain_ms": gain.ms, "gain_ms_max": self.gain_ms_max,
                                           "tick_gain_ms_max": self.tick_gain_ms_max, "gain_method": gain.method,
                                           "captures": gain.count, "relinearizations": self.relinearizations,
                                           "relinearize_wait_ms_max": self.relin.wait_ms_max,
                                           "contacts": list(self.active), "nx": gain.nx,
                                           **({"limits": self.law.limit_stats.summary} if self.config.limits.any else {})}
        self._register(ctl)

    def _relinearize_due(self, obs: BalanceObservation, ctl: Controller) -> bool:
        """A periodic re-linearisation while the reference moves, or the one at rest after it moved."""
        period = self.config.relinearize_period
        if period is None or not self.law.captured or self.law.blend is not None or self.relin.pending is not None:
            return False
        moving = float(np.linalg.norm(self.reference.velocity)) > self.config.moving_speed
        if moving and obs.time - self.last_capture >= period:
            self.after_motion.moved()
            return True
        return self.after_motion.due(obs, ctl.dt, moving)

    # -- the tick --------------------------------------------------------------------------------
    def run(self, ctl: Controller) -> None:
        self.reference.step(ctl.dt)
        changed = self._sync_contacts(ctl)
        if ctl.control_mode == "torque":
            self._feed_measured_wrenches(ctl)
        obs = self.observation = self.observe(ctl)
        self._external_now = self._external(ctl, obs)
        regain = self._estimate(ctl, obs)
        if changed and self.law.captured:
            self.capture(ctl, obs)
        elif regain is not None and self.law.captured:
            self.capture(ctl, regain)
        elif self.relin.due(obs.time):
            pending, gain = self.relin.take()
            self.relinearizations += 1
            if self._pending_b is not None:
                self.feedforward.captured(self._pending_b)
            self._captured(ctl, install(self.law, pending, gain, obs.time))
        elif self._relinearize_due(obs, ctl):
            self._pending_b = self._equilibrium(obs)
            self.relin.submit(self.law, self._geometry(obs, relinearize=True), self.active, self.reference.offset)
            self.last_capture = obs.time
        if not self.law.captured:
            self._hold_still()
            if self.law.waiting(obs):
                self.capture(ctl, obs)
        self.command = None
        if self.law.captured and self.enabled:
            self._apply(self.law.command(self._along_reference(obs)))
        else:
            self._hold_still()
            self._hold_targets()
        ctl.com_reference = (self.law.reference.com if self.law.captured else ctl.real.com()) + self.reference.offset

    def _estimate(self, ctl: Controller, obs: BalanceObservation) -> BalanceObservation | None:
        """Feed the contact estimators (:mod:`~fsm_balance.balance.estimation`); the held-reference
        observation when the belief moved (a re-capture with only K changed)."""
        if self.estimation is None:
            return None
        known = tuple(self.estimation.contacts)
        regain = self.estimation.tick(self.law, obs, surface_samples(ctl, obs, self.active),
                                      lambda s: ctl.datastore.get(approach_key(s)))
        summarize(ctl, self.estimation)
        if tuple(self.estimation.contacts) != known and not self.law.captured:
            self._register(ctl)
        return regain

    # -- the reference wrenches along c*(t) ---------------------------------------------------
    def add_external(self, ctl: Controller, surface: str) -> None:
        """A state is about to make ``surface`` touch (AddContact, mc_rtc's stabilizer external
        wrenches): until it is balanced, its measured wrench less the reading taken now (the
        free-air reading: the weight of what lies beyond the sensor) is a known external wrench."""
        if self.config.external_wrenches != "none" and ctl.measured_wrench(surface) is not None:
            self.externals[surface] = self.world_wrench(ctl, surface)

    def remove_external(self, surface: str) -> None:
        self.externals.pop(surface, None)

    def _external(self, ctl: Controller, obs: BalanceObservation) -> list[ExternalWrench]:
        """The registered external surfaces not balanced yet: their tared measured wrenches, world,
        with their levers from the CoM ("normal": the force along the surface normal, no moment)."""
        if self.config.reference_wrenches != "trajectory" or not self.externals:
            return []
        com = ctl.real.com()
        out: list[ExternalWrench] = []
        for s, (f0, t0) in self.externals.items():
            if s not in obs.surfaces:
                f, t = self.world_wrench(ctl, s)
                R, p = ctl.real.frame_pose(s)
                out.append((p - com, *touch_wrench(f - f0, t - t0, R[:, 2], self.config.external_wrenches)))
        return out

    def _equilibrium(self, obs: BalanceObservation) -> np.ndarray:
        """b of eq. (wrench_feedforward): the reference's acceleration and this tick's external wrenches."""
        acceleration = self.reference.acceleration if self.config.reference_wrenches == "trajectory" else np.zeros(3)
        return equilibrium_rhs(obs.mass, acceleration, self._external_now)

    def _along_reference(self, obs: BalanceObservation) -> BalanceObservation:
        """The observation the law is evaluated on: the wrenches less the reference wrenches' shift."""
        if self.config.reference_wrenches != "trajectory":
            return obs
        R = obs.base_rotation
        levers = np.array([R @ c.position - self.reference.offset for c in obs.contacts])
        return self.feedforward.apply(obs, levers, self._equilibrium(obs), [self.points[c.surface] for c in obs.contacts])

    def _hold_still(self) -> None:
        for task in self.contact_tasks.values():
            task.set_world_acceleration(np.zeros(3), np.zeros(3))

    def _hold_targets(self) -> None:
        """The PD targets (eq. 5.7–5.8) back in world coordinates: the law's, moved with c*(t)."""
        r = self.reference
        com = self.law.targets.com if self.law.targets is not None else r.origin
        self.com_task.set_target(com + r.offset)
        self.com_task.set_target_velocity(r.velocity)
        self.com_task.set_target_acceleration(r.acceleration)
        if self.law.targets is not None:
            self.base_task.set_target(self.law.targets.base_rotation)

    def _apply(self, cmd: BalanceCommand) -> None:
        """Eq. 5.5–5.6 with the PD tasks' accelerations; then the PD targets move on (eq. 5.7–5.8)."""
        self.command = cmd
        com_acc = self.com_task.desired_acceleration()
        base_wdot = self.base_task.desired_acceleration()
        for s, u in cmd.accelerations.items():
            task = self.contact_tasks[s]
            task.set_com_frame_acceleration(u[:3], u[3:], com_acc, base_wdot)
            if cmd.scale[s] != 1.0:
                a = cmd.scale[s] * task.target_acceleration
                task.set_world_acceleration(a[:3], a[3:])
        self._hold_targets()

    def _feed_measured_wrenches(self, ctl: Controller) -> None:
        """Torque mode: the floating-base equation uses the F/T wrenches of the balanced contacts
        (eq. 3.16 with the measured F_B), not free wrench variables a rigid-contact QP would pick."""
        for s in self.active:
            w = ctl.measured_wrench(s)
            if w is not None and ctl.solver.has_contact(s):
                ctl.solver.contact(s).measured_wrench = np.concatenate([np.asarray(w[0], float), np.asarray(w[1], float)])

    def recompute(self, ctl: Controller) -> float:
        """Recompute the gain around the current state (after a tuning change) [ms]."""
        if self.law.captured:
            self.capture(ctl, self.observe(ctl))
        return self.law.gain.ms if self.law.gain is not None else 0.0

    def _register(self, ctl: Controller) -> None:
        """(Re-)register the log entries and panel elements for the current contact set."""
        ctl.logger.remove(self)
        ctl.gui.remove(self)
        register_telemetry(self, ctl)
        if self.estimation is not None:
            register_estimation(self, ctl, self.law, self.estimation)
