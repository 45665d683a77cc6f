"""``AddContact``: bring a robot surface onto an environment surface, then register the contact.

mc_rtc's AddRemoveContact (``type: addContact``), built on a ``surface_transform`` task whose
target moves (a guarded move, no admittance):

1. **approach** — the target is the surface's pose at start expressed in the env surface frame,
   its rotation turned so the robot surface's z is the env surface's normal (``align``, at most
   ``align_speed`` [rad/s], so a tilted hand does not swing the body), and its
   normal offset decreasing at ``velocity`` [m/s] (reached after a linear ``ramp_time`` [s]; the
   speed is also the feed-forward velocity, so a stiff task tracks it without lag). The approach ends when the measured normal force (the surface's
   F/T sensor, environment on robot, ``force_z`` of the DESIGN convention) reaches ``force`` [N],
   or when the target has travelled ``distance`` [m] along the normal.
2. **stop** — the target freezes where the surface is (zero velocity) until the surface moves
   slower than ``stop_speed`` [m/s] (at most ``stop_time`` [s]). Should the force fall below
   ``resume_ratio`` · ``force`` in this phase or the next two (a damping transient on a viscous
   pad, a bounce), the approach goes on from there.
3. **settle** — a CoP admittance levels the surface on the environment: the target turns about
   the surface's x and y axes at ``cop_admittance`` · (τ_x, τ_y) [rad/s] (τ the measured moment,
   surface frame), i.e. it yields to the moment until the CoP is within ``cop_tolerance`` of the
   surface centre (a fraction of its half extents), at most ``settle_time`` [s]. A stiff flat
   contact otherwise rests on an edge of the surface (a few mrad of servo deflection are enough),
   and a balance controller capturing its reference there would keep the CoP on that edge.
   The target then freezes again until the surface turns slower than ``stop_angular_speed``.
4. **handoff** — the approach task's gains fade to zero over ``handoff_time`` [s], so its
   objective becomes "zero surface acceleration", what the registered contact imposes: the QP's
   accelerations do not step when the task leaves.
5. The contact is registered with ``ctl.add_contact`` (the QP holds it from then on;
   CompliantBalance picks it up, re-captures its reference and recomputes its gain). Output ``OK``.

**A known external wrench**: with the persistent balance running (``ctl.balance``), the surface is
registered with it at the start (``add_external``, mc_rtc's stabilizer external wrenches): until
the contact is balanced, its measured wrench less the free-air reading taken then shifts the
balanced contacts' reference wrenches (``fsm_balance/balance/wrench_feedforward.py``), so the
table's push on the hand is not a disturbance the feet fight. Removed at the teardown.

**Measuring as it touches**: through the approach and stop phases the normal force is recorded
against the surface's penetration along the env normal (observed robot, ``ctl.real``); at the
handoff :func:`~fsm_balance.compliance.estimator_approach.first_estimate_from_approach` fits the
contact's normal stiffness and puts it in ``ctl.datastore`` under
:func:`~fsm_balance.balance.estimation.approach_key` (``AddContact::<surface>::normal_stiffness``),
where a balance estimating its contacts (``model: {estimate: true}``) takes it as the new
contact's first normal stiffness. The ``add_contact_done`` event reports it (None: the samples in
contact did not identify a slope).

The surface stops before the contact is registered because a kinematic contact constraint only
cancels the surface's acceleration: registered while moving, it would keep the approach speed.
If neither criterion fires within ``timeout`` [s] the surface is stopped and held without a
contact: output ``Timeout``. A contact already in the controller's set completes at once (``OK``).
The approach task is removed at teardown.

YAML::

    ApproachTable:
      base: AddContact
      surface: RightHand         # robot surface (needs an F/T sensor unless force: null)
      env_surface: TableTop
      velocity: 0.02             # [m/s] along the env surface's normal
      force: 40.0                # [N] normal force that means "in contact" (null: distance only)
      distance: 0.08             # [m] at most this far along the normal
      timeout: 6.0               # [s]
      cop_admittance: 0.05       # [rad/(s.N.m)] levelling before registering (0: none)
      dof: [1, 1, 1, 1, 1, 1]    # of the registered contact (mc_rtc order rx, ry, rz, x, y, z)
      task: {weight: 1.0e4, stiffness: 400.0}
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from fsm_balance.balance.estimation import approach_key
from fsm_balance.compliance.estimator_approach import first_estimate_from_approach
from fsm_balance.config.strict import check, non_negative, positive, ref
from fsm_balance.errors import RuntimeFault
from fsm_balance.fsm.api import Ctl, running_balance
from fsm_balance.fsm.motion import ramped_travel
from fsm_balance.fsm.sensors import ForceGuardedContact
from fsm_balance.fsm.state import ContactSpec, State, StateConfig


def _positive_or_none(value: float | None) -> str | None:
    return None if value is None else positive(value)


def align_z(R: np.ndarray) -> np.ndarray:
    """R turned by the smallest rotation that makes its z axis (0, 0, 1) (yaw about z kept)."""
    z = R[:, 2]
    axis = np.cross(z, [0.0, 0.0, 1.0])
    s, c = float(np.linalg.norm(axis)), float(z[2])
    if s < 1e-12:
        return R.copy() if c > 0 else np.diag([1.0, -1.0, -1.0]) @ R
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return (np.eye(3) + s * K + (1.0 - c) * K @ K) @ R


@dataclass(frozen=True, kw_only=True)
class SurfaceTaskConfig:
    """The surface_transform task that moves the robot surface."""

    weight: float = field(default=1.0e4, metadata=check(non_negative))
    stiffness: float = field(default=400.0, metadata=check(non_negative))  # [1/s^2]
    damping: float | None = field(default=None, metadata=check(non_negative))  # [1/s], None: 2 sqrt(stiffness)


@dataclass(frozen=True, kw_only=True)
class AddContactConfig(StateConfig):
    surface: str = field(metadata=ref("surface"))  # robot surface
    env_surface: str = field(metadata=ref("env_surface"))
    velocity: float = field(default=0.02, metadata=check(positive))  # [m/s] approach speed along the normal
    ramp_time: float = field(default=0.2, metadata=check(non_negative))  # [s] from rest to ``velocity``
    force: float | None = field(default=30.0, metadata=check(_positive_or_none))  # [N] contact detected; None: distance only
    distance: float = field(default=0.1, metadata=check(positive))  # [m] maximum travel along the normal
    timeout: float = field(default=10.0, metadata=check(positive))  # [s]
    resume_ratio: float = field(default=0.5, metadata=check(positive))  # force below this share of ``force`` after stopping: approach on
    stop_speed: float = field(default=5e-4, metadata=check(positive))  # [m/s] "stopped" before registering
    stop_angular_speed: float = field(default=2e-3, metadata=check(positive))  # [rad/s] "stopped" after levelling
    stop_time: float = field(default=0.5, metadata=check(positive))  # [s] stop phases end after this even if still moving
    align: bool = True  # turn the surface's z onto the env normal while approaching
    align_speed: float = field(default=0.5, metadata=check(positive))  # [rad/s] of that turn
    cop_admittance: float = field(default=0.05, metadata=check(non_negative))  # [rad/(s.N.m)] 0: no levelling
    cop_tolerance: float = field(default=0.2, metadata=check(positive))  # CoP within this fraction of the half extents
    settle_time: float = field(default=1.0, metadata=check(non_negative))  # [s] levelling at most this long
    handoff_time: float = field(default=0.1, metadata=check(non_negative))  # [s] task gains fade out before registering
    dof: tuple[float, float, float, float, float, float] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    friction: float = field(default=0.7, metadata=check(positive))
    task: SurfaceTaskConfig = field(default_factory=SurfaceTaskConfig)


class AddContact(ForceGuardedContact, State):
    """Guarded approach of a robot surface along an environment surface's normal (module docstring)."""

    Config = AddContactConfig
    outputs = ("OK", "Timeout")

    def start(self, ctl: Ctl) -> None:
        cfg = self.config
        ctl.logger.add(self, f"add_contact/{cfg.surface}/force", lambda: self.normal_force(ctl), unit="N")  # measured normal force
        self.spec = ContactSpec(robot_surface=cfg.surface, env_surface=cfg.env_surface, dof=cfg.dof, friction=cfg.friction)
        self.elapsed = 0.0  # [s]
        self.stop_elapsed = 0.0  # [s]
        self.segment_time = 0.0  # [s] in the current approach segment
        self.base_travel = 0.0  # [m] travelled before it
        self.settle_elapsed = 0.0  # [s]
        self.cop = np.zeros(2)  # [m] measured CoP, surface frame
        self.touch: list[tuple[float, float]] = []  # (penetration [m] along -normal, normal force [N]) while approaching
        self.phase = "approach"
        self.reason = ""
        self.task = None
        self.external: Any = None  # the persistent balance told of this touch (its external wrench)
        if self.spec.key in ctl.contacts:
            self.phase = "done"
            self.reason = "already in contact"
            return
        if cfg.force is not None and ctl.measured_wrench(cfg.surface) is None:
            raise RuntimeFault(f"{self.name}: no force measurement on surface '{cfg.surface}' (its sensor gave no sample)")
        self.task = self.add_task(ctl, ctl.new_task("surface_transform", f"{self.name}_approach", {
            "surface": cfg.surface, "env_surface": cfg.env_surface, "weight": cfg.task.weight, "stiffness": cfg.task.stiffness,
            **({"dimWeight": [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]} if ctl.module.surfaces[cfg.surface].point else {}),  # a point: position only
            **({"damping": cfg.task.damping} if cfg.task.damping is not None else {})}))
        t0, R0 = self.task.offset_of_current_pose()
        self.start_offset = t0.copy()  # [m] env frame
        self.start_rotation = R0  # env <- surface at start
        self.align_rotvec = pin.log3(R0.T @ align_z(R0)) if cfg.align else np.zeros(3)  # [rad] surface axes
        self.rotation = R0
        self.task.set_offset(t0, self.rotation)
        ctl.fsm_event("add_contact_start", {"state": self.name, "surface": cfg.surface, "env_surface": cfg.env_surface,
                                            "gap": float(t0[2])})
        balance = running_balance(ctl)
        if balance is not None:  # the touch is a known external wrench until it is balanced
            balance.add_external(ctl, cfg.surface)
            self.external = balance

    def teardown(self, ctl: Ctl) -> None:
        if self.external is not None:
            self.external.remove_external(self.config.surface)

    def normal_force(self, ctl: Ctl) -> float | None:
        """Measured normal force [N] on the surface (environment on robot, > 0 pushing)."""
        w = ctl.measured_wrench(self.config.surface)
        return None if w is None else float(w[0][2])

    def run(self, ctl: Ctl) -> bool:
        cfg = self.config
        self.elapsed += ctl.dt
        if self.phase == "done":
            self.output("OK")
            return True
        fz = self.normal_force(ctl)
        if self.phase in ("approach", "stop") and fz is not None:
            self.touch.append((-float(self.task.normal @ ctl.real.frame_pose(cfg.surface)[1]), fz))
        if self.phase in ("stop", "settle", "hold") and self.reason == "force" and fz is not None and fz < cfg.resume_ratio * cfg.force:
            self._resume(ctl, fz)
        if self.phase == "approach":
            self.segment_time += ctl.dt
            step, speed = ramped_travel(self.segment_time, cfg.velocity, cfg.ramp_time)  # [m], [m/s]
            travel = self.base_travel + step
            angle = float(np.linalg.norm(self.align_rotvec))
            if angle > 0.0:
                self.rotation = self.start_rotation @ pin.exp3(min(1.0, cfg.align_speed * self.elapsed / angle) * self.align_rotvec)
            self.task.set_offset(self.start_offset - np.array([0.0, 0.0, min(travel, cfg.distance)]), self.rotation)
            self.task.set_target_velocity(np.concatenate([-speed * self.task.normal, np.zeros(3)]))
            if cfg.force is not None and fz is not None and fz >= cfg.force:
                self._stop(ctl, "force")
            elif travel >= cfg.distance:
                self._stop(ctl, "distance")
            elif self.elapsed >= cfg.timeout:
                self._stop(ctl, "timeout")
        elif self.phase == "stop":
            self.stop_elapsed += ctl.dt
            speed = float(np.linalg.norm(ctl.robot.frame_velocity(cfg.surface)[0]))
            if speed < cfg.stop_speed or self.stop_elapsed >= cfg.stop_time:
                if self.reason == "timeout":
                    self.phase = "done"
                    self.output("Timeout")
                    ctl.fsm_event("add_contact_timeout", {"state": self.name, "surface": cfg.surface, "force": fz})
                    return True
                self.phase = "settle"
        elif self.phase == "settle":
            self.settle_elapsed += ctl.dt
            if self._levelled(ctl) or self.settle_elapsed >= cfg.settle_time:
                self.phase = "hold"
                self.stop_elapsed = 0.0
        elif self.phase == "hold":
            self.stop_elapsed += ctl.dt
            v, w = ctl.robot.frame_velocity(cfg.surface)
            still = float(np.linalg.norm(v)) < cfg.stop_speed and float(np.linalg.norm(w)) < cfg.stop_angular_speed
            if still or self.stop_elapsed >= cfg.stop_time:
                self.phase = "handoff"
                self.handoff_elapsed = 0.0
                self.gains = (self.task.stiffness, self.task.damping)
        if self.phase == "handoff":
            self.handoff_elapsed += ctl.dt
            left = max(0.0, 1.0 - self.handoff_elapsed / cfg.handoff_time) if cfg.handoff_time > 0.0 else 0.0
            self.task.set_stiffness(left * self.gains[0], left * self.gains[1])
            if left == 0.0:
                stiffness = self._measured_stiffness(ctl)
                ctl.add_contact(self.spec)
                self.phase = "done"
                self.output("OK")
                ctl.fsm_event("add_contact_done", {"state": self.name, "surface": cfg.surface, "reason": self.reason,
                                                   "force": fz, "cop": self.cop.tolist(), "elapsed": self.elapsed,
                                                   "normal_stiffness": stiffness})
                return True
        return False

    def _measured_stiffness(self, ctl: Ctl) -> float | None:
        """The approach's force-vs-penetration slope [N/m] into ``ctl.datastore`` (module docstring)."""
        if not self.touch:
            return None
        penetration, force = np.array(self.touch).T
        estimate = first_estimate_from_approach(penetration, force)
        if estimate is None:
            return None
        ctl.datastore[approach_key(self.config.surface)] = estimate
        return estimate.value

    def _levelled(self, ctl: Ctl) -> bool:
        """One CoP-admittance step; True once the CoP is inside the tolerance rectangle."""
        cfg = self.config
        w = ctl.measured_wrench(cfg.surface)
        if w is None or cfg.cop_admittance == 0.0:
            return True
        f, tau = np.asarray(w[0], float), np.asarray(w[1], float)
        if f[2] <= 0.0:
            return False
        self.cop = np.array([-tau[1] / f[2], tau[0] / f[2]])
        half = np.asarray(ctl.module.surfaces[cfg.surface].half_extents)
        if np.all(np.abs(self.cop) <= cfg.cop_tolerance * half):
            return True
        rate = cfg.cop_admittance * np.array([tau[0], tau[1], 0.0])  # [rad/s] surface axes: yield to the moment
        self.rotation = self.rotation @ pin.exp3(rate * ctl.dt)
        self.task.set_offset(rotation=self.rotation)
        return False

    def _resume(self, ctl: Ctl, fz: float) -> None:
        """The force fell back once the surface stopped (a damping transient, a bounce): approach on."""
        self.base_travel = float(self.start_offset[2] - self.task.offset_translation[2])
        self.segment_time = 0.0
        self.phase = "approach"
        self.stop_elapsed = self.settle_elapsed = 0.0
        self.reason = ""
        ctl.fsm_event("add_contact_resume", {"state": self.name, "surface": self.config.surface, "force": fz})

    def _stop(self, ctl: Ctl, reason: str) -> None:
        """Freeze the target at the surface's current pose (normal offset), zero velocity."""
        self.reason = reason
        self.phase = "stop"
        here, _R = self.task.offset_of_current_pose()
        offset = self.task.offset_translation.copy()
        offset[2] = here[2]
        self.task.set_offset(offset, self.rotation)
        self.task.set_target_velocity(np.zeros(6))
        ctl.fsm_event("add_contact_stop", {"state": self.name, "surface": self.config.surface, "reason": reason})


STATES = {"AddContact": AddContact}
