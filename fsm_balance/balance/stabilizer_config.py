"""Typed configuration of mc_rtc's LIPM stabilizer (``LIPMStabilizerTask``, JVRC1 defaults)."""

from __future__ import annotations

from dataclasses import dataclass, field

from fsm_balance.balance.compliant_config import unit_interval
from fsm_balance.config.strict import Vec3, check, key, non_negative, positive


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
    velocity_filter_gain: float = field(default=0.8, metadata=check(unit_interval))
    edge_margin: float | None = field(default=None, metadata=check(non_negative))  # [m] freeze the foot admittance at the sole edge; None: never (mc_rtc)


@dataclass(frozen=True, kw_only=True)
class FDQPWeights:
    """Weights of the force-distribution QP."""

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
