"""``RemoveContact``: unload a contact, remove it, and lift the robot surface away.

mc_rtc's AddRemoveContact (``type: removeContact``), on a ``surface_transform`` task whose target
moves along the environment surface's outward normal:

1. **unload** — the contact stays in the controller's set (a balance controller keeps it in its
   model and redistributes the load as it goes), but its kinematic QP constraint is released and
   the task, weighted above a balance controller's contact task, moves the surface away at
   ``unload_velocity`` [m/s] (after a ``ramp_time`` [s] speed ramp) until the measured normal
   force is at most ``force`` [N]. On a compliant contact the force falls by the contact's
   stiffness times the travel, so the unloading takes about F / (k · unload_velocity).
2. **remove** — ``ctl.remove_contact``: the QP and CompliantBalance drop it (CompliantBalance
   re-captures on the remaining contacts, its commands blended from the old ones).
3. **lift** — the target keeps moving away at ``velocity`` [m/s] until it is ``distance`` [m]
   from where the contact was removed, then stops; the state completes (``OK``) once the surface
   is slower than ``stop_speed``.

If the force does not drop within ``unload_timeout`` [s] (the robot leans on the contact), the
surface is held where it is and the contact is kept, its constraint restored: output ``Timeout``.
A surface that is not in contact completes at once (``OK``). The task is removed at teardown.

YAML::

    LeaveTable:
      base: RemoveContact
      surface: LeftHand          # robot surface (needs an F/T sensor unless force: null)
      env_surface: TableTop      # optional: the contact of `surface`, whichever it is
      force: 10.0                # [N] unloaded at or below this normal force (null: no unloading)
      unload_velocity: 0.01      # [m/s]
      velocity: 0.03             # [m/s] lift speed
      distance: 0.05             # [m] lift after the removal
      task: {weight: 1.0e5, stiffness: 400.0}
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fsm_balance.config.strict import check, non_negative, positive, ref
from fsm_balance.errors import RuntimeFault
from fsm_balance.fsm.api import Ctl
from fsm_balance.fsm.motion import ramped_travel
from fsm_balance.fsm.sensors import ForceGuardedContact
from fsm_balance.fsm.state import State, StateConfig


def _positive_or_none(value: float | None) -> str | None:
    return None if value is None else positive(value)


@dataclass(frozen=True, kw_only=True)
class RemoveTaskConfig:
    """The surface_transform task that moves the robot surface (above CompliantBalance's 1e4)."""

    weight: float = field(default=1.0e5, metadata=check(non_negative))
    stiffness: float = field(default=400.0, metadata=check(non_negative))  # [1/s^2]
    damping: float | None = field(default=None, metadata=check(non_negative))  # [1/s], None: 2 sqrt(stiffness)


@dataclass(frozen=True, kw_only=True)
class RemoveContactConfig(StateConfig):
    surface: str = field(metadata=ref("surface"))  # robot surface
    env_surface: str | None = field(default=None, metadata=ref("env_surface"))  # None: the contact of `surface`
    force: float | None = field(default=10.0, metadata=check(_positive_or_none))  # [N] unloaded at or below; None: no unloading
    unload_velocity: float = field(default=0.01, metadata=check(positive))  # [m/s] away from the env surface while unloading
    unload_timeout: float = field(default=5.0, metadata=check(positive))  # [s]
    velocity: float = field(default=0.03, metadata=check(positive))  # [m/s] lift speed after the removal
    distance: float = field(default=0.05, metadata=check(non_negative))  # [m] lift after the removal
    ramp_time: float = field(default=0.2, metadata=check(non_negative))  # [s] speed ramps
    stop_speed: float = field(default=1e-3, metadata=check(positive))  # [m/s] "stopped" at the end of the lift
    stop_time: float = field(default=0.5, metadata=check(positive))  # [s] complete after this even if still moving
    task: RemoveTaskConfig = field(default_factory=RemoveTaskConfig)


class RemoveContact(ForceGuardedContact, State):
    """Unload, remove and lift a contact (module docstring)."""

    Config = RemoveContactConfig
    outputs = ("OK", "Timeout")

    def start(self, ctl: Ctl) -> None:
        cfg = self.config
        ctl.logger.add(self, f"remove_contact/{cfg.surface}/force", lambda: self.normal_force(ctl), unit="N")  # measured normal force
        self.elapsed = 0.0  # [s] in the current phase
        self.phase = "unload"
        self.task = None
        self.spec = next((c for c in ctl.contacts.values() if c.robot_surface == cfg.surface
                          and (cfg.env_surface is None or c.env_surface == cfg.env_surface)), None)
        if self.spec is None:
            self.phase = "done"
            self.output("OK")
            ctl.fsm_event("remove_contact_skip", {"state": self.name, "surface": cfg.surface, "reason": "not in contact"})
            return
        if cfg.force is not None and ctl.measured_wrench(cfg.surface) is None:
            raise RuntimeFault(f"{self.name}: no force measurement on surface '{cfg.surface}' (its sensor gave no sample)")
        self.task = self.add_task(ctl, ctl.new_task("surface_transform", f"{self.name}_lift", {
            "surface": cfg.surface, "env_surface": self.spec.env_surface, "weight": cfg.task.weight,
            **({"dimWeight": [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]} if ctl.module.surfaces[cfg.surface].point else {}),  # a point: position only
            "stiffness": cfg.task.stiffness, **({"damping": cfg.task.damping} if cfg.task.damping is not None else {})}))
        self.offset, self.rotation = self.task.offset_of_current_pose()  # [m], env <- surface
        self.task.set_offset(self.offset, self.rotation)
        self.saved_dof: tuple[float, ...] | None = None
        if ctl.solver.has_contact(cfg.surface):
            contact = ctl.solver.contact(cfg.surface)
            self.saved_dof = tuple(contact.dof)
            contact.set_dof((0.0,) * 6)
        ctl.fsm_event("remove_contact_start", {"state": self.name, "surface": cfg.surface, "env_surface": self.spec.env_surface,
                                               "force": self.normal_force(ctl)})

    def normal_force(self, ctl: Ctl) -> float | None:
        """Measured normal force [N] on the surface (environment on robot, > 0 pushing)."""
        w = ctl.measured_wrench(self.config.surface)
        return None if w is None else float(w[0][2])

    def _move(self, base: float, velocity: float) -> float:
        """Target at ``base`` + the ramped travel along the normal in this phase; the travel [m]."""
        travel, speed = ramped_travel(self.elapsed, velocity, self.config.ramp_time)
        self.task.set_offset(self.offset + np.array([0.0, 0.0, base + travel]), self.rotation)
        self.task.set_target_velocity(np.concatenate([speed * self.task.normal, np.zeros(3)]))
        return travel

    def run(self, ctl: Ctl) -> bool:
        cfg = self.config
        if self.phase == "done":
            return True
        self.elapsed += ctl.dt
        fz = self.normal_force(ctl)
        if self.phase == "unload":
            self.unload_travel = self._move(0.0, cfg.unload_velocity)
            if cfg.force is None or (fz is not None and fz <= cfg.force):
                ctl.remove_contact(self.spec)
                ctl.fsm_event("remove_contact_done", {"state": self.name, "surface": cfg.surface, "force": fz,
                                                      "unload_travel": self.unload_travel})
                self.phase, self.elapsed = "lift", 0.0
            elif self.elapsed >= cfg.unload_timeout:
                self._hold()
                if self.saved_dof is not None and ctl.solver.has_contact(cfg.surface):
                    ctl.solver.contact(cfg.surface).set_dof(self.saved_dof)
                self.phase = "done"
                self.output("Timeout")
                ctl.fsm_event("remove_contact_timeout", {"state": self.name, "surface": cfg.surface, "force": fz})
                return True
        elif self.phase == "lift":
            travel = self._move(self.unload_travel, cfg.velocity)
            if travel >= cfg.distance:
                self._hold()
                self.phase, self.elapsed = "stop", 0.0
        elif self.phase == "stop":
            speed = float(np.linalg.norm(ctl.robot.frame_velocity(cfg.surface)[0]))
            if speed < cfg.stop_speed or self.elapsed >= cfg.stop_time:
                self.phase = "done"
                self.output("OK")
                return True
        return False

    def _hold(self) -> None:
        """Freeze the target where it is, zero velocity."""
        self.task.set_target_velocity(np.zeros(6))


STATES = {"RemoveContact": RemoveContact}
