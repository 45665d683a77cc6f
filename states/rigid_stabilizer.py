"""``RigidStabilizer``: the rigid-contact baseline of the thesis (§4.3.1), mc_rtc's LIPM stabilizer.

The stabilizer of Murooka et al. 2021 / mc_rtc's ``LIPMStabilizerTask`` for a robot standing on
its feet, with every contact assumed rigid. Per tick:

1. **DCM feedback** (LIPM, ω = √(g/h), h the CoM height above the soles): from the measured
   (``ctl.real``) CoM c and velocity ċ, ξ = c + ċ/ω and the errors e_c = c* − c, e_ċ = −ċ,
   e_ξ = e_c + e_ċ/ω (horizontal). The integral term is mc_rtc's exponential moving average of
   e_ξ (time constant ``integrator_time_constant``, clamped to ``max_average_error``), the
   derivative term mc_rtc's stationary-offset filter of ω (e_ξ − e_zmp) (the DCM error rate
   estimated from the measured ZMP, its average over ``derivator_time_constant`` removed):

       c̈_d = ω (k_p e_ξ + k_i ē_ξ + k_d ė_ξ) + ω k_ċ e_ċ

2. **Desired wrench**: f_d = m (c̈_d + g ẑ), no moment about the measured CoM; its ZMP on the
   sole plane is the desired ZMP (≈ c − c̈_d/ω²).
3. **Distribution** (mc_rtc's ``distributeWrench``): a small QP over the surface-frame wrench of
   each foot in contact, minimising w_net ‖Σ wrench − desired‖² (about the desired ZMP),
   w_ankle ‖ankle torques‖² (anisotropic) and w_pressure ‖pressure ratio‖² (the ZMP's position
   between the ankles) subject to each sole's contact wrench cone (f_z ≥ ``min_pressure``, the
   inscribed friction pyramid μ/√2, the CoP inside the sole rectangle, the yaw-torque bounds).
   The contacts are the feet's poses at start, levelled (mc_rtc's contact poses): on the tilted
   measured soles the nearly free yaw torques would buy horizontal moments and the CoP targets
   of the two feet would split apart (that made the robot fall on pads).
4. **Foot damping control**: one ``cop`` task per foot (CoP admittance ``admittance.cop``
   [rad/(s.N.m)], mc_rtc's copAdmittance, on the ankle torques) tracks the distributed CoP and
   force, plus the foot force-difference control (``admittance.dfz``, ``dfz_damping``) and the
   vertical drift compensation (``vdc.frequency``) as feed-forward velocities. The feet's
   contact constraints are released on rx, ry and z while the state runs (mc_rtc's contact
   dof ``[0, 0, 1, 1, 1, 0]``): the foot tasks command those axes. In position mode on a rigid
   floor a tilt of the control model's foot is ankle servo torque: force control through the
   servo stiffness.
5. **CoM task**: by default (``tasks.com.feedforward: false``, mc_rtc) it holds the reference
   and the DCM feedback acts through the feet only. With ``feedforward: true`` it tracks a
   commanded CoM integrated from c̈_d (target, target velocity and feed-forward acceleration; z
   held), kept within ``max_lead`` of the measured CoM (anti-windup: while a sole tips the
   measured CoM does not follow); with ``saturate`` the commanded acceleration is the one of the
   *distributed* (feasible) wrench, ω²(c − ZMP_distributed). On JVRC-1 (position mode, 0.1 s
   pushes at the torso, ``fsm-balance compare``) the feed-forward variant has less CoM error
   but keeps the soles flat for smaller pushes than the default (75 N against 100 N forward on
   a rigid floor) and falls earlier on pads (175 N against 200 N forward).
   Pelvis and torso orientation tasks keep their orientations from the start.

The reference CoM is the measured CoM at start (``reference: measured``) or the middle of the
feet at that height (``reference: feet``); it is published as ``ctl.com_reference``. Signals
(``rigid/...``) give the DCM error, desired/measured/distributed ZMP, the desired wrench and
every foot's target and measured CoP and force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from qpsolvers import solve_qp

from fsm_balance.config.strict import Vec3, check, key, non_negative, positive, ref
from fsm_balance.errors import ConfigError
from fsm_balance.fsm.state import State, StateConfig

GRAVITY = 9.81  # [m/s^2]
CONTACT_DOF = (0.0, 0.0, 1.0, 1.0, 1.0, 0.0)  # mc_rtc order (rx, ry, rz, x, y, z): tilt and height free
ANKLE_WEIGHTS = np.array([1e-3, 1e-3, 1e-4, 1.0, 1.0, 1e-4])  # (fx, fy, fz, τx, τy, τz) of mc_rtc's FDQP


@dataclass(frozen=True, kw_only=True)
class DCMTrackingConfig:
    """mc_rtc's ``dcm_tracking`` (JVRC1 robot-module defaults)."""

    prop: float = field(default=5.0, metadata=check(non_negative))  # k_p
    integral: float = field(default=10.0, metadata=check(non_negative))  # k_i
    deriv: float = field(default=0.5, metadata=check(non_negative))  # k_d
    comd_error: float = field(default=1.0, metadata=check(non_negative))  # k_ċ
    integrator_time_constant: float = field(default=10.0, metadata=check(positive))  # [s]
    derivator_time_constant: float = field(default=1.0, metadata=check(positive))  # [s]
    max_average_error: float = field(default=0.05, metadata=check(positive))  # [m] clamp of ē_ξ


@dataclass(frozen=True, kw_only=True)
class StabilizerAdmittanceConfig:
    """Foot damping control gains (mc_rtc's ``admittance``)."""

    cop: tuple[float, float] = field(default=(0.01, 0.01), metadata=check(non_negative))  # [rad/(s.N.m)] (x, y) of the CoP
    dfz: float = field(default=1e-4, metadata=check(non_negative))  # [m/(s.N)] force-difference admittance
    dfz_damping: float = field(default=0.0, metadata=check(non_negative))  # [1/s] on the height difference
    max_angular_velocity: float = field(default=0.3, metadata=check(positive))  # [rad/s] foot tilt rate clamp
    max_linear_velocity: float = field(default=0.1, metadata=check(positive))  # [m/s]
    velocity_filter_gain: float = field(default=0.8, metadata=check(lambda v: None if 0.0 <= v < 1.0 else "must be in [0, 1)"))
    edge_margin: float | None = field(default=None, metadata=check(non_negative))  # [m] freeze the foot admittance at the sole edge; None: never (mc_rtc)


@dataclass(frozen=True, kw_only=True)
class FDQPWeights:
    net_wrench: float = field(default=1e4, metadata=check(positive))
    ankle_torque: float = field(default=100.0, metadata=check(positive))
    pressure: float = field(default=1.0, metadata=check(positive))


@dataclass(frozen=True, kw_only=True)
class VDCConfig:
    frequency: float = field(default=1.0, metadata=check(non_negative))  # [1/s] vertical drift compensation


@dataclass(frozen=True, kw_only=True)
class StabilizerCoMConfig:
    weight: float = field(default=1000.0, metadata=check(non_negative))
    stiffness: float = field(default=1000.0, metadata=check(non_negative))  # [1/s^2] tracking of the commanded CoM
    damping: float | None = field(default=None, metadata=check(non_negative))  # [1/s]; None: 2 sqrt(stiffness)
    dim_weight: Vec3 = field(default=(1.0, 1.0, 1.0), metadata=key("dimWeight", **check(non_negative)))
    feedforward: bool = False  # True: the CoM task's target follows c̈_d (CoM strategy); False: hold the reference (mc_rtc)
    max_lead: float | None = field(default=0.02, metadata=check(positive))  # [m] feed-forward anti-windup: |command − measured| bound
    saturate: bool = True  # command the CoM acceleration of the distributed (feasible) wrench


@dataclass(frozen=True, kw_only=True)
class OrientationTaskConfig:
    weight: float = field(default=100.0, metadata=check(non_negative))
    stiffness: float = field(default=10.0, metadata=check(non_negative))  # [1/s^2]


@dataclass(frozen=True, kw_only=True)
class FootTaskConfig:
    weight: float = field(default=1e5, metadata=check(non_negative))
    stiffness: float = field(default=1.0, metadata=check(non_negative))  # [1/s^2]
    damping: float = field(default=100.0, metadata=check(non_negative))  # [1/s] velocity tracking


@dataclass(frozen=True, kw_only=True)
class StabilizerTasksConfig:
    com: StabilizerCoMConfig = field(default_factory=StabilizerCoMConfig)
    pelvis: OrientationTaskConfig = field(default_factory=OrientationTaskConfig)
    torso: OrientationTaskConfig = field(default_factory=OrientationTaskConfig)
    contact: FootTaskConfig = field(default_factory=FootTaskConfig)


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


@dataclass
class FootContact:
    """One foot of the distribution: its contact frame and sole (world)."""

    name: str
    rotation: np.ndarray  # world <- surface
    position: np.ndarray  # [m] sole centre
    ankle: np.ndarray  # [m] ankle point (the surface's body origin)
    half_extents: tuple[float, float]  # [m] (x, y)


@dataclass
class Distribution:
    wrenches: dict[str, tuple[np.ndarray, np.ndarray]]  # surface -> (force, torque), surface frame
    net_force: np.ndarray  # [N] world
    net_moment: np.ndarray  # [N.m] world, about the world origin
    success: bool


def wrench_to_world(foot: FootContact, force: np.ndarray, torque: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Surface-frame wrench about the sole centre → world force and moment about the origin."""
    f = foot.rotation @ force
    return f, foot.rotation @ torque + np.cross(foot.position, f)


def zmp_of(force: np.ndarray, moment: np.ndarray, height: float) -> np.ndarray:
    """The point of the plane z = ``height`` about which the wrench has no horizontal moment [m]."""
    fz = max(float(force[2]), 1e-9)
    return np.array([(height * force[0] - moment[1]) / fz, (moment[0] + height * force[1]) / fz, height])


def contact_wrench_cone(half_extents: tuple[float, float], friction: float) -> np.ndarray:
    """(17, 6) rows G with G (f, τ) ≤ (−f_z,min, 0, …): a rectangular sole's wrench cone.

    Caron, Pham and Nakamura 2015 (mc_rtc's ``wrenchFaceMatrix``) with the inscribed friction
    pyramid μ' = μ/√2, in the surface frame about the sole centre: the first row is −f_z (the
    minimum pressure), then |f_x|, |f_y| ≤ μ' f_z, the CoP in the rectangle |τ_x| ≤ Y f_z,
    |τ_y| ≤ X f_z, and the yaw bounds τ_min ≤ τ_z ≤ τ_max (8 rows).
    """
    X, Y = half_extents
    mu = friction / math.sqrt(2.0)
    rows = [[0.0, 0.0, -1.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, -mu, 0.0, 0.0, 0.0], [-1.0, 0.0, -mu, 0.0, 0.0, 0.0],
            [0.0, 1.0, -mu, 0.0, 0.0, 0.0], [0.0, -1.0, -mu, 0.0, 0.0, 0.0],
            [0.0, 0.0, -Y, 1.0, 0.0, 0.0], [0.0, 0.0, -Y, -1.0, 0.0, 0.0],
            [0.0, 0.0, -X, 0.0, 1.0, 0.0], [0.0, 0.0, -X, 0.0, -1.0, 0.0]]
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            # τ_min: −μ(X+Y) f_z + s1 (Y f_x − μ τ_x) + s2 (X f_y − μ τ_y) − τ_z ≤ 0
            rows.append([s1 * Y, s2 * X, -mu * (X + Y), -s1 * mu, -s2 * mu, -1.0])
            # τ_max: τ_z + s1 (Y f_x + μ τ_x) + s2 (X f_y + μ τ_y) − μ(X+Y) f_z ≤ 0
            rows.append([s1 * Y, s2 * X, -mu * (X + Y), s1 * mu, s2 * mu, 1.0])
    return np.array(rows)


def distribute_wrench(feet: list[FootContact], force: np.ndarray, moment: np.ndarray, zmp: np.ndarray, *,
                      friction: float, min_pressure: float, weights: FDQPWeights) -> Distribution:
    """mc_rtc's force-distribution QP (see the module docstring); ``moment`` about the world origin.

    Variables: each foot's wrench (force, torque) in its surface frame about the sole centre.
    """
    n = len(feet)
    nv = 6 * n
    rows_A: list[np.ndarray] = []
    rows_b: list[np.ndarray] = []
    net = np.zeros((6, nv))
    for i, foot in enumerate(feet):
        R = foot.rotation
        r = foot.position - zmp
        net[:3, 6 * i:6 * i + 3] = R
        net[3:, 6 * i:6 * i + 3] = pin.skew(r) @ R
        net[3:, 6 * i + 3:6 * i + 6] = R
    desired = np.concatenate([force, moment - np.cross(zmp, force)])
    w_net = math.sqrt(weights.net_wrench)
    rows_A.append(w_net * net)
    rows_b.append(w_net * desired)
    w_ankle = math.sqrt(weights.ankle_torque)
    for i, foot in enumerate(feet):
        r_local = foot.rotation.T @ (foot.position - foot.ankle)
        about_ankle = np.zeros((6, nv))
        about_ankle[:3, 6 * i:6 * i + 3] = np.eye(3)
        about_ankle[3:, 6 * i:6 * i + 3] = pin.skew(r_local)
        about_ankle[3:, 6 * i + 3:6 * i + 6] = np.eye(3)
        rows_A.append(w_ankle * ANKLE_WEIGHTS[:, None] * about_ankle)
        rows_b.append(np.zeros(6))
    if n == 2:
        a, b = feet[0].ankle[:2], feet[1].ankle[:2]
        d = b - a
        ratio_b = float(np.clip(np.dot(zmp[:2] - a, d) / max(np.dot(d, d), 1e-12), 0.0, 1.0))
        row = np.zeros((1, nv))
        row[0, 2] = ratio_b  # ratio_b f_a,z = (1 − ratio_b) f_b,z
        row[0, 8] = -(1.0 - ratio_b)
        rows_A.append(math.sqrt(weights.pressure) * row)
        rows_b.append(np.zeros(1))
    A = np.vstack(rows_A)
    b = np.concatenate(rows_b)
    P = A.T @ A + 1e-9 * np.eye(nv)
    q = -A.T @ b
    G_rows: list[np.ndarray] = []
    h_rows: list[float] = []
    for i, foot in enumerate(feet):
        o = 6 * i
        for row, bound in zip(contact_wrench_cone(foot.half_extents, friction), [-min_pressure] + [0.0] * 16):
            full = np.zeros(nv)
            full[o:o + 6] = row
            G_rows.append(full)
            h_rows.append(bound)
    x = solve_qp(P, q, np.array(G_rows), np.array(h_rows), solver="daqp")
    success = x is not None
    if x is None:  # keep the weight on the feet, CoPs centred
        x = np.zeros(nv)
        for i in range(n):
            x[6 * i + 2] = max(float(force[2]) / n, min_pressure)
    wrenches = {}
    F, M = np.zeros(3), np.zeros(3)
    for i, foot in enumerate(feet):
        f, t = x[6 * i:6 * i + 3].copy(), x[6 * i + 3:6 * i + 6].copy()
        wrenches[foot.name] = (f, t)
        fw, mw = wrench_to_world(foot, f, t)
        F += fw
        M += mw
    return Distribution(wrenches, F, M, success)


class RigidStabilizer(State):
    """mc_rtc's LIPM stabilizer under the rigid-contact assumption (see the module docstring)."""

    Config = RigidStabilizerConfig

    # -- start / teardown ---------------------------------------------------------------------
    def start(self, ctl: Any) -> None:
        cfg = self.config
        self.feet = self._feet(ctl)
        if not self.feet:
            raise ConfigError(f"{self.name}: no foot contact to stabilize (contacts: {[c.robot_surface for c in ctl.contacts.values()]})")
        for s in self.feet:
            if ctl.measured_wrench(s) is None:
                raise ConfigError(f"{self.name}: surface '{s}' has no force sensor; the stabilizer needs one per foot")
        self.elapsed = 0.0  # [s]
        self.mass = float(ctl.real.mass)  # [kg]
        self.contacts = {s: self._contact(ctl, s) for s in self.feet}  # the distribution's contacts, fixed
        self.sole_height = float(np.mean([c.position[2] for c in self.contacts.values()]))  # [m] ZMP plane
        com = ctl.real.com().copy()
        if cfg.reference == "feet":
            com[:2] = np.mean([ctl.real.frame_pose(s)[1][:2] for s in self.feet], axis=0)
        if cfg.com_height is not None:
            com[2] = self.sole_height + cfg.com_height
        self.com_target = com  # [m] c*
        self.omega = math.sqrt(GRAVITY / (self.com_target[2] - self.sole_height))  # [1/s]
        self.dcm_average = np.zeros(3)  # ē_ξ [m]
        self.deriv_average = np.zeros(3)  # moving average of ω (e_ξ − e_zmp) [m/s]
        self.dcm_velocity_error = np.zeros(3)  # ė_ξ [m/s]
        self.dcm_error = np.zeros(3)
        self.zmp_measured = self.com_target.copy()
        self.zmp_measured[2] = self.sole_height
        tc = cfg.tasks.com
        com_raw: dict[str, Any] = {"weight": tc.weight, "stiffness": tc.stiffness, "dimWeight": list(tc.dim_weight)}
        if tc.damping is not None:
            com_raw["damping"] = tc.damping
        self.com_task = self.add_task(ctl, ctl.new_task("com", f"{self.name}_com", com_raw))
        self.com_command = ctl.robot.com().copy()  # [m] commanded CoM of the control robot
        self.com_offset = self.com_command - ctl.real.com()  # [m] control − measured CoM at start (servo sag)
        self.com_command_velocity = np.zeros(3)  # [m/s]
        self.com_task.set_target(self.com_command)
        for key_, body in (("pelvis", ctl.module.root_link), ("torso", ctl.module.config.torso_body)):
            oc = getattr(cfg.tasks, key_)
            if body and oc.weight > 0.0:
                self.add_task(ctl, ctl.new_task("orientation", f"{self.name}_{key_}", {"weight": oc.weight, "stiffness": oc.stiffness, "body": body}))
        adm = cfg.admittance
        ct = cfg.tasks.contact
        self.foot_tasks = {}
        for s in self.feet:
            self.foot_tasks[s] = self.add_task(ctl, ctl.new_task("cop", f"{self.name}_{s}", {
                "surface": s, "weight": ct.weight, "stiffness": ct.stiffness, "damping": ct.damping,
                "admittance": {"couple": [adm.cop[1], adm.cop[0], 0.0] if cfg.enabled else [0.0, 0.0, 0.0], "force": [0.0, 0.0, 0.0]},
                "max_velocity": {"angular": [adm.max_angular_velocity] * 3, "linear": [adm.max_linear_velocity] * 3},
                "velocity_filter_gain": adm.velocity_filter_gain, "edge_margin": adm.edge_margin,
            }))
            f, t = ctl.measured_wrench(s)
            self.foot_tasks[s].set_target_wrench(_cop(f, t), f)
            if ctl.solver.has_contact(s):
                ctl.solver.contact(s).set_dof(CONTACT_DOF)
        self.desired_force = np.array([0.0, 0.0, self.mass * GRAVITY])
        self.distribution: Distribution | None = None
        self.distribution_failures = 0
        ctl.com_reference = self.com_target.copy()
        d = cfg.dcm_tracking
        ctl.summary_sections["rigid_stabilizer"] = {
            "state": self.name, "feet": list(self.feet), "omega": self.omega, "com_height": float(self.com_target[2] - self.sole_height),
            "gains": {"prop": d.prop, "integral": d.integral, "deriv": d.deriv, "comd_error": d.comd_error},
            "cop_admittance": list(adm.cop), "dfz_admittance": adm.dfz, "vdc_frequency": cfg.vdc.frequency,
        }
        ctl.fsm_event("stabilizer_reference", {"state": self.name, "com": self.com_target.tolist(), "omega": self.omega})

    def _feet(self, ctl: Any) -> tuple[str, ...]:
        current = [c.robot_surface for c in ctl.contacts.values()]
        if self.config.contacts:
            return tuple(s for s in self.config.contacts if s in current)
        feet = ctl.module.config.feet or current
        return tuple(s for s in current if s in feet)

    def teardown(self, ctl: Any) -> None:
        for s in self.feet:
            spec = next((c for c in ctl.contacts.values() if c.robot_surface == s), None)
            if spec is not None and ctl.solver.has_contact(s):
                ctl.solver.remove_contact(s)
                ctl.solver.add_contact(spec)
        summary = ctl.summary_sections.get("rigid_stabilizer")
        if summary is not None:
            summary["distribution_failures"] = self.distribution_failures

    # -- the tick ------------------------------------------------------------------------------
    def run(self, ctl: Any) -> bool:
        self.elapsed += ctl.dt
        feet = [self.contacts[s] for s in self.feet]
        wrenches = {s: ctl.measured_wrench(s) for s in self.feet}
        F, M = np.zeros(3), np.zeros(3)
        for s in self.feet:  # the measured net wrench, on the measured soles
            R, p = ctl.real.frame_pose(s)
            f = R @ np.asarray(wrenches[s][0], float)
            F += f
            M += R @ np.asarray(wrenches[s][1], float) + np.cross(p, f)
        in_the_air = F[2] < self.config.min_pressure
        if not in_the_air:
            self.zmp_measured = zmp_of(F, M, self.sole_height)
        com_acc = self.desired_com_acceleration(ctl, in_the_air)
        self.desired_force = self.mass * (com_acc + np.array([0.0, 0.0, GRAVITY]))
        com = ctl.real.com()
        desired_moment = np.cross(com, self.desired_force)
        self.zmp_desired = zmp_of(self.desired_force, desired_moment, self.sole_height)
        dist = distribute_wrench(feet, self.desired_force, desired_moment, self.zmp_desired, friction=self.config.friction,
                                 min_pressure=self.config.min_pressure if len(feet) > 1 else 0.0, weights=self.config.fdqp_weights)
        self.distribution_failures += int(not dist.success)
        self.distribution = dist
        self.zmp_distributed = zmp_of(dist.net_force, dist.net_moment, self.sole_height)
        if self.config.enabled:
            for s, (f, t) in dist.wrenches.items():
                self.foot_tasks[s].set_target_wrench(_cop(f, t), f)
        self._foot_force_difference(ctl, wrenches)
        self._com_task(ctl, com, com_acc)
        self._publish(ctl, wrenches, com_acc)
        if self.config.duration is not None and self.elapsed >= self.config.duration:
            self.output("OK")
            return True
        return False

    def _contact(self, ctl: Any, surface: str) -> FootContact:
        """The contact of ``surface`` (captured at start from the measured robot), levelled: the sole's
        position and yaw, the floor's roll and pitch (mc_rtc's contact pose). Distribution targets
        are expressed in this frame and used as the sole's own (they differ by the sole's tilt)."""
        R, p = ctl.real.frame_pose(surface)
        yaw = math.atan2(R[1, 0], R[0, 0])
        R_level = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
        ankle = R.T @ (ctl.real.frame_pose(ctl.module.surfaces[surface].body)[1] - p)  # surface frame
        return FootContact(surface, R_level, p, p + R_level @ ankle, ctl.module.surfaces[surface].half_extents)

    def desired_com_acceleration(self, ctl: Any, in_the_air: bool = False) -> np.ndarray:
        """c̈_d of the DCM feedback (updates the integrator and the derivator) [m/s^2]."""
        d = self.config.dcm_tracking
        w, dt = self.omega, ctl.dt
        com, comd = ctl.real.com(), ctl.real.com_velocity()
        com_error = self.com_target - com
        comd_error = -comd
        com_error[2] = comd_error[2] = 0.0
        self.dcm_error = com_error + comd_error / w
        if in_the_air:
            self.deriv_average[:] = 0.0
            self.dcm_velocity_error[:] = 0.0
            self.dcm_average += (np.zeros(3) - self.dcm_average) * dt / d.integrator_time_constant
        else:
            zmp_target = np.array([self.com_target[0], self.com_target[1], self.sole_height])
            zmp_error = zmp_target - self.zmp_measured
            zmp_error[2] = 0.0
            rate = w * (self.dcm_error - zmp_error)
            self.deriv_average += (rate - self.deriv_average) * dt / d.derivator_time_constant
            self.dcm_velocity_error = rate - self.deriv_average
            self.dcm_average += (self.dcm_error - self.dcm_average) * dt / d.integrator_time_constant
        self.dcm_average = np.clip(self.dcm_average, -d.max_average_error, d.max_average_error)
        if not self.config.enabled:
            return np.zeros(3)
        return w * (d.prop * self.dcm_error + d.integral * self.dcm_average + d.deriv * self.dcm_velocity_error) + w * d.comd_error * comd_error

    def _foot_force_difference(self, ctl: Any, wrenches: dict[str, Any]) -> None:
        """mc_rtc's foot force-difference control and vertical drift compensation (two feet)."""
        self.dfz_error = 0.0
        self.vdc_error = 0.0
        if len(self.feet) != 2 or not self.config.enabled:
            for task in self.foot_tasks.values():
                task.set_feedforward_velocity(np.zeros(3), np.zeros(3))
            return
        a, b = (self.foot_tasks[s] for s in self.feet)
        Ra, Rb = (ctl.robot.frame_pose(s)[0] for s in self.feet)
        fa_d, fb_d = (self.contacts[s].rotation @ self.foot_tasks[s].target_force for s in self.feet)
        fa, fb = (ctl.real.frame_pose(s)[0] @ np.asarray(wrenches[s][0], float) for s in self.feet)
        self.dfz_error = float((fa_d[2] - fb_d[2]) - (fa[2] - fb[2]))
        za_t, zb_t = a.target_position[2], b.target_position[2]
        za, zb = (ctl.robot.frame_pose(s)[1][2] for s in self.feet)
        height_error = (za_t - zb_t) - (za - zb)
        self.vdc_error = float((za_t + zb_t) - (za + zb))
        adm = self.config.admittance
        dz_ctrl = adm.dfz * self.dfz_error - adm.dfz_damping * height_error
        dz_vdc = self.config.vdc.frequency * self.vdc_error
        a.set_feedforward_velocity(Ra.T @ np.array([0.0, 0.0, 0.5 * (dz_vdc - dz_ctrl)]), np.zeros(3))
        b.set_feedforward_velocity(Rb.T @ np.array([0.0, 0.0, 0.5 * (dz_vdc + dz_ctrl)]), np.zeros(3))

    def _com_task(self, ctl: Any, com: np.ndarray, com_acc: np.ndarray) -> None:
        tc = self.config.tasks.com
        if not (tc.feedforward and self.config.enabled):
            self.com_task.set_target(self.com_command)
            self.com_task.set_target_velocity(np.zeros(3))
            self.com_task.set_target_acceleration(np.zeros(3))
            self.com_acc_command = np.zeros(3)
            return
        acc = com_acc.copy()
        if tc.saturate:
            acc[:2] = self.omega ** 2 * (com[:2] - self.zmp_distributed[:2])
        acc[2] = 0.0
        self.com_acc_command = acc
        dt = ctl.dt
        self.com_command_velocity = self.com_command_velocity + acc * dt
        self.com_command = self.com_command + self.com_command_velocity * dt
        if tc.max_lead is not None:
            anchor = com + self.com_offset
            lead = self.com_command[:2] - anchor[:2]
            clipped = np.clip(lead, -tc.max_lead, tc.max_lead)
            hit = clipped != lead
            self.com_command[:2] = anchor[:2] + clipped
            self.com_command_velocity[:2][hit] = ctl.real.com_velocity()[:2][hit]
        self.com_command[2] = self.com_target[2] + self.com_offset[2]
        self.com_command_velocity[2] = 0.0
        self.com_task.set_target(self.com_command)
        self.com_task.set_target_velocity(self.com_command_velocity)
        self.com_task.set_target_acceleration(acc)

    def _publish(self, ctl: Any, wrenches: dict[str, Any], com_acc: np.ndarray) -> None:
        real = ctl.real
        ctl.publish("rigid/dcm", real.com() + real.com_velocity() / self.omega)
        ctl.publish("rigid/dcm_error", self.dcm_error.copy())
        ctl.publish("rigid/dcm_average_error", self.dcm_average.copy())
        ctl.publish("rigid/dcm_velocity_error", self.dcm_velocity_error.copy())
        ctl.publish("rigid/com_acc_desired", com_acc.copy())
        ctl.publish("rigid/com_acc_command", self.com_acc_command.copy())
        ctl.publish("rigid/com_command", self.com_command.copy())
        ctl.publish("rigid/zmp_desired", self.zmp_desired.copy())
        ctl.publish("rigid/zmp_measured", self.zmp_measured.copy())
        ctl.publish("rigid/zmp_distributed", self.zmp_distributed.copy())
        ctl.publish("rigid/wrench_desired", np.concatenate([self.desired_force, np.cross(real.com(), self.desired_force)]))
        ctl.publish("rigid/dfz_error", self.dfz_error)
        ctl.publish("rigid/vdc_error", self.vdc_error)
        for s, task in self.foot_tasks.items():
            f, t = wrenches[s]
            ctl.publish(f"rigid/{s}/force_target", task.target_force.copy())
            ctl.publish(f"rigid/{s}/cop_target", task.target_cop.copy())
            ctl.publish(f"rigid/{s}/force", np.asarray(f, float).copy())
            ctl.publish(f"rigid/{s}/cop", _cop(np.asarray(f, float), np.asarray(t, float)))


def _cop(force: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """CoP (x, y) [m] in the surface frame; the sole centre without normal force."""
    fz = float(force[2])
    if fz <= 1e-6:
        return np.zeros(2)
    return np.array([-torque[1] / fz, torque[0] / fz])


STATES = {"RigidStabilizer": RigidStabilizer}
