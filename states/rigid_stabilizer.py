"""``RigidStabilizer``: the rigid-contact baseline of the thesis (§4.3.1), mc_rtc's LIPM stabilizer.

A thin driver (mc_rtc's ``StabilizerStandingState``) of the components in
:mod:`fsm_balance.balance` for a robot standing on its feet, every contact assumed rigid. Per tick:

1. **DCM feedback** (:class:`~fsm_balance.balance.DCMFeedback`) from the measured CoM and ZMP
   gives c̈_d; the desired wrench is f_d = m (c̈_d − g) with no moment about the measured CoM.
2. **Distribution** (:func:`~fsm_balance.balance.distribute_wrench`) over the feet's contacts,
   the feet's poses at start, levelled (mc_rtc's contact poses): on the tilted measured soles the
   nearly free yaw torques would buy horizontal moments and the CoP targets would split apart.
3. **Foot damping control**: one ``cop`` task per foot (CoP admittance ``admittance.cop``) tracks
   the distributed CoP and force, plus the force-difference control and the vertical drift
   compensation (:func:`~fsm_balance.balance.force_difference`) as feed-forward velocities. The
   feet's contact constraints are released on rx, ry and z (mc_rtc's contact dof
   ``[0, 0, 1, 1, 1, 0]``).
4. **CoM task** (:class:`~fsm_balance.balance.CoMCommand`): the reference held (mc_rtc), or with
   ``tasks.com.feedforward`` a commanded CoM integrated from c̈_d. Pelvis and torso orientation
   tasks keep their orientations from the start.

The reference CoM is the measured CoM at start (``reference: measured``) or the middle of the
feet at that height (``reference: feet``), published as ``ctl.com_reference``. Log entries
``rigid/...`` give the DCM error, the ZMPs, the desired wrench and every foot's target and
measured CoP and force; GUI category "Rigid stabilizer".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from fsm_balance.balance import (
    CoMCommand,
    DCMFeedback,
    Distribution,
    FootContact,
    desired_force,
    distribute_wrench,
    force_difference,
)
from fsm_balance.balance.driving import check_force_sensors, release, restore
from fsm_balance.balance.stabilizer_config import (
    DCMTrackingConfig,
    FDQPWeights,
    StabilizerAdmittanceConfig,
    StabilizerTasksConfig,
    VDCConfig,
)
from fsm_balance.balance.stabilizer_telemetry import register_telemetry
from fsm_balance.config.strict import check, non_negative, positive, ref
from fsm_balance.errors import ConfigError
from fsm_balance.fsm.api import Ctl
from fsm_balance.fsm.state import State, StateConfig
from fsm_balance.mechanics import Wrench, zmp

CONTACT_DOF = (0.0, 0.0, 1.0, 1.0, 1.0, 0.0)  # mc_rtc order (rx, ry, rz, x, y, z): tilt and height free


@dataclass(frozen=True, kw_only=True)
class RigidStabilizerConfig(StateConfig):
    contacts: tuple[str, ...] = field(default=(), metadata=ref("surface"))  # () = the controller's contacts on the module's feet
    com_height: float | None = field(default=None, metadata=check(positive))  # [m] above the soles; None: from the robot at start
    reference: Literal["measured", "feet"] = "measured"
    dcm_tracking: DCMTrackingConfig = field(default_factory=DCMTrackingConfig)
    admittance: StabilizerAdmittanceConfig = field(default_factory=StabilizerAdmittanceConfig)
    vdc: VDCConfig = field(default_factory=VDCConfig)
    fdqp_weights: FDQPWeights = field(default_factory=FDQPWeights)
    friction: float = field(default=0.7, metadata=check(positive))  # Coulomb μ of the distribution
    min_pressure: float = field(default=15.0, metadata=check(non_negative))  # [N] per foot in double support
    tasks: StabilizerTasksConfig = field(default_factory=StabilizerTasksConfig)
    duration: float | None = field(default=None, metadata=check(positive))  # [s] complete after; None: never
    enabled: bool = True  # False: hold the reference, no force feedback


def _cop(force: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """CoP (x, y) [m] in the surface frame; the sole centre without normal force (mechanics' rule)."""
    return Wrench(force, torque).cop_or(np.zeros(2))


class RigidStabilizer(State):
    """mc_rtc's LIPM stabilizer under the rigid-contact assumption (see the module docstring)."""

    Config = RigidStabilizerConfig
    replaces_balance: ClassVar[bool] = True  # a scenario whose FSM runs it keeps the persistent balance off

    @classmethod
    def validate_definition(cls, definition: Any, library: Any) -> None:
        """Load time: each foot to stabilise (``contacts``, else the module's ``feet``) has a force sensor."""
        module = library.ctx.services.get("module")
        feet = definition.config.contacts or (tuple(module.config.feet) if module is not None else ())
        check_force_sensors(definition, library, feet, "the stabilizer needs one per foot")

    def start(self, ctl: Ctl) -> None:
        cfg = self.config
        self.feet = self._feet(ctl)
        if not self.feet or any(ctl.measured_wrench(s) is None for s in self.feet):
            raise ConfigError(f"{self.name}: no sensed foot contact to stabilize (feet {list(self.feet)}, contacts "
                              f"{[c.robot_surface for c in ctl.contacts.values()]})")
        self.elapsed = 0.0  # [s]
        self.mass = float(ctl.real.mass)  # [kg]
        self.contacts = {s: self._contact(ctl, s) for s in self.feet}  # the distribution's contacts, fixed
        sole_height = float(np.mean([c.position[2] for c in self.contacts.values()]))  # [m] ZMP plane
        com = ctl.real.com().copy()
        if cfg.reference == "feet":
            com[:2] = np.mean([ctl.real.frame_pose(s)[1][:2] for s in self.feet], axis=0)
        if cfg.com_height is not None:
            com[2] = sole_height + cfg.com_height
        self.dcm = DCMFeedback(cfg.dcm_tracking, com, sole_height)
        self.zmp_measured = np.array([com[0], com[1], sole_height])
        tc = cfg.tasks.com
        self.com_task = self.add_task(ctl, ctl.task_of("com", f"{self.name}_com", weight=tc.weight, stiffness=tc.stiffness,
                                                       damping=tc.damping, dim_weight=tc.dim_weight))
        command = ctl.robot.com().copy()
        self.com_command = CoMCommand(tc, command, command - ctl.real.com(), com[2])
        self.com_task.set_target(command)
        for key_, body in (("pelvis", ctl.module.root_link), ("torso", ctl.module.config.torso_body)):
            oc = getattr(cfg.tasks, key_)
            if body and oc.weight > 0.0:
                self.add_task(ctl, ctl.task_of("orientation", f"{self.name}_{key_}", weight=oc.weight, stiffness=oc.stiffness, body=body))
        adm, ct = cfg.admittance, cfg.tasks.contact
        self.foot_tasks: dict[str, Any] = {}
        for s in self.feet:
            self.foot_tasks[s] = self.add_task(ctl, ctl.task_of(
                "cop", f"{self.name}_{s}", surface=s, weight=ct.weight, stiffness=ct.stiffness, damping=ct.damping,
                admittance={"couple": (adm.cop[1], adm.cop[0], 0.0) if cfg.enabled else (0.0, 0.0, 0.0), "force": (0.0, 0.0, 0.0)},
                max_velocity={"angular": (adm.max_angular_velocity,) * 3, "linear": (adm.max_linear_velocity,) * 3},
                velocity_filter_gain=adm.velocity_filter_gain, edge_margin=adm.edge_margin))
            f, t = ctl.measured_wrench(s)
            self.foot_tasks[s].set_target_wrench(_cop(f, t), f)
            release(ctl, (s,), CONTACT_DOF)
        self.desired_force = desired_force(self.mass, np.zeros(3))
        self.com_acc = np.zeros(3)
        self.zmp_desired = self.zmp_distributed = self.zmp_measured.copy()
        self.distribution: Distribution | None = None
        self.distribution_failures = 0
        self.dfz_error = self.vdc_error = 0.0
        self.wrenches: dict[str, Any] = {s: ctl.measured_wrench(s) for s in self.feet}
        self.enabled = cfg.enabled
        ctl.com_reference = com.copy()
        d = cfg.dcm_tracking
        ctl.summary_sections["rigid_stabilizer"] = {
            "state": self.name, "feet": list(self.feet), "omega": self.dcm.omega, "com_height": float(com[2] - sole_height),
            "gains": {"prop": d.prop, "integral": d.integral, "deriv": d.deriv, "comd_error": d.comd_error},
            "cop_admittance": list(adm.cop), "dfz_admittance": adm.dfz, "vdc_frequency": cfg.vdc.frequency,
        }
        ctl.fsm_event("stabilizer_reference", {"state": self.name, "com": com.tolist(), "omega": self.dcm.omega})
        register_telemetry(self, ctl)

    def _feet(self, ctl: Ctl) -> tuple[str, ...]:
        current = [c.robot_surface for c in ctl.contacts.values()]
        if self.config.contacts:
            return tuple(s for s in self.config.contacts if s in current)
        feet = ctl.module.config.feet or current
        return tuple(s for s in current if s in feet)

    def _contact(self, ctl: Ctl, surface: str) -> FootContact:
        """The contact of ``surface`` (captured at start from the measured robot), levelled: the sole's
        position and yaw, the floor's roll and pitch (mc_rtc's contact pose)."""
        R, p = ctl.real.frame_pose(surface)
        yaw = math.atan2(R[1, 0], R[0, 0])
        R_level = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
        ankle = R.T @ (ctl.real.frame_pose(ctl.module.surfaces[surface].body)[1] - p)  # surface frame
        return FootContact(surface, R_level, p, p + R_level @ ankle, ctl.module.surfaces[surface].half_extents)

    def teardown(self, ctl: Ctl) -> None:
        restore(ctl, self.feet)
        summary = ctl.summary_sections.get("rigid_stabilizer")
        if summary is not None:
            summary["distribution_failures"] = self.distribution_failures

    # -- the tick ------------------------------------------------------------------------------
    def run(self, ctl: Ctl) -> bool:
        cfg = self.config
        self.elapsed += ctl.dt
        self.wrenches = {s: ctl.measured_wrench(s) for s in self.feet}
        total = Wrench.zero()
        for s in self.feet:  # the measured net wrench, on the measured soles
            total = total + Wrench(self.wrenches[s][0], self.wrenches[s][1]).to_world(*ctl.real.frame_pose(s))
        in_the_air = total.force[2] < cfg.min_pressure
        sole_height = self.dcm.sole_height
        if not in_the_air:
            self.zmp_measured = zmp(total.force, total.torque, sole_height)
        com = ctl.real.com()
        self.com_acc = self.dcm.update(com, ctl.real.com_velocity(), self.zmp_measured, dt=ctl.dt, in_the_air=in_the_air, enabled=self.enabled)
        self.desired_force = desired_force(self.mass, self.com_acc)
        moment = np.cross(com, self.desired_force)
        self.zmp_desired = zmp(self.desired_force, moment, sole_height)
        feet = [self.contacts[s] for s in self.feet]
        dist = distribute_wrench(feet, self.desired_force, moment, self.zmp_desired, friction=cfg.friction,
                                 min_pressure=cfg.min_pressure if len(feet) > 1 else 0.0, weights=cfg.fdqp_weights)
        self.distribution_failures += int(not dist.success)
        self.distribution = dist
        self.zmp_distributed = zmp(dist.net_force, dist.net_moment, sole_height)
        if self.enabled:
            for s, (f, t) in dist.wrenches.items():
                self.foot_tasks[s].set_target_wrench(_cop(f, t), f)
        self._foot_force_difference(ctl)
        self._com_task(ctl, com)
        if cfg.duration is not None and self.elapsed >= cfg.duration:
            self.output("OK")
            return True
        return False

    def _foot_force_difference(self, ctl: Ctl) -> None:
        self.dfz_error = self.vdc_error = 0.0
        if len(self.feet) != 2 or not self.enabled:
            for task in self.foot_tasks.values():
                task.set_feedforward_velocity(np.zeros(3), np.zeros(3))
            return
        a, b = (self.foot_tasks[s] for s in self.feet)
        fd = force_difference(
            self.config.admittance, self.config.vdc.frequency,
            target_fz=tuple(float((self.contacts[s].rotation @ self.foot_tasks[s].target_force)[2]) for s in self.feet),
            measured_fz=tuple(float((ctl.real.frame_pose(s)[0] @ np.asarray(self.wrenches[s][0], float))[2]) for s in self.feet),
            target_z=(a.target_position[2], b.target_position[2]), z=tuple(ctl.robot.frame_pose(s)[1][2] for s in self.feet))
        self.dfz_error, self.vdc_error = fd.dfz_error, fd.vdc_error
        for task, s, v in ((a, self.feet[0], fd.velocity_a), (b, self.feet[1], fd.velocity_b)):
            task.set_feedforward_velocity(ctl.robot.frame_pose(s)[0].T @ np.array([0.0, 0.0, v]), np.zeros(3))

    def _com_task(self, ctl: Ctl, com: np.ndarray) -> None:
        cmd = self.com_command
        active = self.config.tasks.com.feedforward and self.enabled
        cmd.update(com, ctl.real.com_velocity(), self.com_acc, self.zmp_distributed, self.dcm.omega, dt=ctl.dt, active=active)
        self.com_task.set_target(cmd.position)
        self.com_task.set_target_velocity(cmd.velocity if active else np.zeros(3))
        self.com_task.set_target_acceleration(cmd.acceleration)


STATES = {"RigidStabilizer": RigidStabilizer}
