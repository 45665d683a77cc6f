"""``CompliantBalance``: the thesis' balance–force controller on a whole-body QP (thesis fig. 3.7 / 5.2).

A thin driver of :class:`fsm_balance.balance.CompliantLaw`. Per tick it follows the controller's
contact set (one ``contact_acceleration`` task per balanced contact, highest weight; their
kinematic contact rows released), builds the law's observation — CoM, base and their rates from
the observed robot, each contact's CoM-frame kinematics (eq. 5.1–5.4) from the QP's robot
(``contact_feedback: control``, thesis fig. 3.7) or the observed one, the F/T wrenches in world
axes — and applies the law's commands: CoM-frame contact accelerations turned into world targets
with the CoM and base-orientation PD tasks' accelerations (eq. 5.5–5.8). The reference is
captured once the robot has settled, and again whenever the balanced contact set changes. With
``model: {estimate: true}`` the belief follows the online contact estimates and the gain is
recomputed around the held reference when they move (:mod:`fsm_balance.balance.estimation`).
Telemetry is registered on ``ctl.logger`` / ``ctl.gui`` (category "Compliant balance").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from fsm_balance.balance import BalanceCommand, BalanceObservation, CompliantLaw, CompliantLawConfig
from fsm_balance.balance.driving import CompositeInertia, check_force_sensors, observe, release, restore
from fsm_balance.balance.compliant_telemetry import register_telemetry
from fsm_balance.balance.estimation import BalanceEstimation, approach_key, surface_samples
from fsm_balance.balance.estimation_telemetry import register_estimation, summarize
from fsm_balance.balance.predicted_wrench import ConstraintsConfig, PredictedWrenchLimits
from fsm_balance.config.strict import check, non_negative, positive, ref
from fsm_balance.errors import ConfigError
from fsm_balance.fsm.state import State, StateConfig


@dataclass(frozen=True, kw_only=True)
class PDTaskConfig:
    stiffness: float = field(default=100.0, metadata=check(non_negative))  # [1/s^2] k_p of eq. 5.7/5.8
    damping: float = field(default=30.0, metadata=check(non_negative))  # [1/s] k_d
    weight: float = field(default=10.0, metadata=check(non_negative))


@dataclass(frozen=True, kw_only=True)
class CompliantBalanceConfig(StateConfig, CompliantLawConfig):
    contacts: tuple[str, ...] = field(default=(), metadata=ref("surface"))  # () = the controller's contacts
    force_noise: float = field(default=0.0, metadata=check(non_negative))  # [N] std, added to measured forces
    torque_noise: float = field(default=0.0, metadata=check(non_negative))  # [N.m] std
    com_task: PDTaskConfig = field(default_factory=PDTaskConfig)
    base_task: PDTaskConfig = field(default_factory=PDTaskConfig)
    contact_weight: float = field(default=1e4, metadata=check(positive))
    constraints: ConstraintsConfig = field(default_factory=ConstraintsConfig)
    duration: float | None = field(default=None, metadata=check(positive))  # [s] complete after; None: never
    contact_feedback: Literal["control", "measured"] = "control"  # contact kinematics: the QP robot (thesis fig. 3.7) or the observed one
    enabled: bool = True


class CompliantBalance(State):
    """The compliant balance controller (thesis ch. 2, 3 and 5)."""

    Config = CompliantBalanceConfig

    @classmethod
    def validate_definition(cls, definition: Any, library: Any) -> None:
        c = definition.config.constraints
        backend = library.ctx.services.get("solver_backend")
        if c.any and backend not in (None, "native"):
            raw = definition.raw.get("constraints")
            raise ConfigError("constraints (friction/cop) need solver.backend: native (PlaCo takes no extra rows)",
                              mark=getattr(raw, "mark", definition.mark), path=f"states.{definition.name}.constraints")
        check_force_sensors(definition, library, definition.config.contacts, "the balance needs one per contact")

    def start(self, ctl: Any) -> None:
        cfg = self.config
        self.law = CompliantLaw(cfg, dt=ctl.dt, capture_at_once=ctl.control_mode == "torque",
                                half_extents={n: sf.half_extents for n, sf in ctl.module.surfaces.items()})
        self.enabled = cfg.enabled
        self.elapsed = 0.0  # [s]
        self._rng = np.random.default_rng(0)
        self._inertia = CompositeInertia(ctl.real.model)
        pd = {k: {"weight": c.weight, "stiffness": c.stiffness, "damping": c.damping} for k, c in (("com", cfg.com_task), ("base", cfg.base_task))}
        self.com_task = self.add_task(ctl, ctl.task_of("com", f"{self.name}_com", **pd["com"]))
        self.base_task = self.add_task(ctl, ctl.task_of("orientation", f"{self.name}_base", body=ctl.module.root_link, **pd["base"]))
        self.contact_tasks: dict[str, Any] = {}  # the balanced contacts' tasks
        self.frames: dict[str, Any] = {}  # every contact task made: the previous law's kinematics during a blend
        self.active: tuple[str, ...] = ()
        self.observation: BalanceObservation | None = None
        self.command: BalanceCommand | None = None
        self.estimation = BalanceEstimation(cfg.model.estimation) if cfg.model.estimate else None
        ctl.com_reference = ctl.real.com().copy()
        self._register(ctl)

    # -- the contact set -------------------------------------------------------------------------
    def wanted_contacts(self, ctl: Any) -> tuple[str, ...]:
        current = [c.robot_surface for c in ctl.contacts.values()]
        return tuple(s for s in self.config.contacts if s in current) if self.config.contacts else tuple(current)

    def _sync_contacts(self, ctl: Any) -> bool:
        """Follow the controller's contact set; True when it changed (a new reference is due)."""
        wanted = self.wanted_contacts(ctl)
        if wanted == self.active:
            return False
        for s in [s for s in self.active if s not in wanted]:
            self.remove_task(ctl, self.contact_tasks.pop(s))
        for s in [s for s in wanted if s not in self.active]:
            # a point contact (a quadruped's foot) has no commanded rotation: linear rows only
            rows = (1.0, 1.0, 1.0, 0.0, 0.0, 0.0) if ctl.module.surfaces[s].point else 1.0
            task = ctl.task_of("contact_acceleration", f"{self.name}_{s}", surface=s, weight=self.config.contact_weight,
                               dim_weight=rows)
            self.contact_tasks[s] = self.frames[s] = self.add_task(ctl, task)
        restore(ctl, tuple(s for s in self.active if s not in wanted))
        self.active = wanted
        if ctl.control_mode == "torque":  # compliant feet move: no rigid kinematic rows in torque mode
            release(ctl, wanted)
        return True

    # -- observation -----------------------------------------------------------------------------
    def world_wrench(self, ctl: Any, surface: str) -> tuple[np.ndarray, np.ndarray]:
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

    def observe(self, ctl: Any) -> BalanceObservation:
        measured = self.config.contact_feedback == "measured" and ctl.control_mode == "position"
        return observe(ctl, self.frames, self.law.observed_surfaces(self.active), lambda s: self.world_wrench(ctl, s),
                       measured_kinematics=measured, base_frame=self.base_task.frame, inertia=self._inertia)

    # -- lifecycle -------------------------------------------------------------------------------
    def capture(self, ctl: Any, obs: BalanceObservation) -> None:
        """Take ``obs`` as the reference of the balanced contacts; recompute the gain."""
        gain = self.law.capture(obs, self.active)
        self._hold_targets()
        release(ctl, self.active)
        c = self.config.constraints
        if c.any and not ctl.solver.has_constraint(f"{self.name}_wrench"):
            ctl.solver.add_constraint(PredictedWrenchLimits(
                f"{self.name}_wrench", self.law, c, measured_wrench=ctl.measured_wrench, observed=ctl.real,
                half_extents={s: ctl.module.surfaces[s].half_extents for s in ctl.module.surfaces}))
        ctl.com_reference = obs.com.copy()
        ctl.fsm_event("balance_reference", {"state": self.name, "contacts": list(self.active), "gain_ms": gain.ms, "method": gain.method})
        ctl.summary_sections["balance"] = {"gain_ms": gain.ms, "gain_method": gain.method, "captures": gain.count,
                                           "contacts": list(self.active), "nx": gain.nx,
                                           **({"limits": self.law.limit_stats.summary} if self.config.limits.any else {})}
        self._register(ctl)

    def _hold_targets(self) -> None:
        targets = self.law.targets
        self.com_task.set_target(targets.com)
        self.base_task.set_target(targets.base_rotation)

    def run(self, ctl: Any) -> bool:
        cfg = self.config
        self.elapsed += ctl.dt
        changed = self._sync_contacts(ctl)
        if ctl.control_mode == "torque":
            self._feed_measured_wrenches(ctl)
        obs = self.observation = self.observe(ctl)
        regain = self._estimate(ctl, obs)
        if (changed or regain is not None) and self.law.captured:
            self.capture(ctl, obs if changed else regain)
        if not self.law.captured:
            self._hold_still()
            if self.law.waiting(obs):
                self.capture(ctl, obs)
        self.command = None
        if self.law.captured and self.enabled:
            self._apply(self.law.command(obs))
        elif self.law.captured:
            self._hold_still()
        if cfg.duration is not None and self.elapsed >= cfg.duration:
            self.output("OK")
            return True
        return False

    def _estimate(self, ctl: Any, obs: BalanceObservation) -> BalanceObservation | None:
        """Feed the contact estimators; the held-reference observation when the belief moved."""
        if self.estimation is None:
            return None
        known = tuple(self.estimation.contacts)
        regain = self.estimation.tick(self.law, obs, surface_samples(ctl, obs, self.active),
                                      lambda s: ctl.datastore.get(approach_key(s)))
        summarize(ctl, self.estimation)
        if tuple(self.estimation.contacts) != known and not self.law.captured:
            self._register(ctl)
        return regain

    def _hold_still(self) -> None:
        for task in self.contact_tasks.values():
            task.set_world_acceleration(np.zeros(3), np.zeros(3))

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

    def _feed_measured_wrenches(self, ctl: Any) -> None:
        """Torque mode: the floating-base equation uses the F/T wrenches of the balanced contacts
        (eq. 3.16 with the measured F_B), not free wrench variables a rigid-contact QP would pick."""
        for s in self.active:
            w = ctl.measured_wrench(s)
            if w is not None and ctl.solver.has_contact(s):
                ctl.solver.contact(s).measured_wrench = np.concatenate([np.asarray(w[0], float), np.asarray(w[1], float)])

    def teardown(self, ctl: Any) -> None:
        ctl.solver.remove_constraint(f"{self.name}_wrench")
        restore(ctl, self.active)

    def recompute(self, ctl: Any) -> float:
        """Recompute the gain around the current state (after a tuning change) [ms]."""
        if self.law.captured:
            self.capture(ctl, self.observe(ctl))
        return self.law.gain.ms if self.law.gain is not None else 0.0

    def _register(self, ctl: Any) -> None:
        """(Re-)register this state's log entries and panel elements for the current contact set."""
        ctl.logger.remove(self)
        ctl.gui.remove(self)
        register_telemetry(self, ctl)
        if self.estimation is not None:
            register_estimation(self, ctl, self.law, self.estimation)


STATES = {"CompliantBalance": CompliantBalance}
