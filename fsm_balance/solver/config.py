"""The ``solver:`` section of a scenario: one frozen :class:`SolverConfig`, read by both backends.

The strict loader (:mod:`fsm_balance.config.strict`) checks every field (the ``Literal`` choices,
the ranges in ``metadata``, :meth:`JointLimitsConfig.__check__`) when the scenario is loaded;
the backends read the dataclass as it is. The control mode and the control period are not
solver settings (they belong to ``simulation:`` and ``timestep``): :class:`QPSolver` takes
them as arguments.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from fsm_balance.config.strict import check, non_negative, positive

QP_SOLVERS = ("daqp", "quadprog", "proxqp", "osqp")
ControlMode = Literal["position", "torque"]


@dataclass(frozen=True, kw_only=True)
class JointLimitsConfig:
    """Velocity-damper joint limits (eq. 3.11–3.14)."""

    enabled: bool = True  # position and velocity limits (PlaCo: its own formulation)
    damper: float = field(default=0.5, metadata=check(positive))  # ζ [rad/s]
    interval: float = field(default=0.1, metadata=check(positive))  # q_i as a fraction of the range
    security: float = field(default=0.01, metadata=check(non_negative))  # q_s as a fraction of the range
    velocity_scale: float = field(default=1.0, metadata=check(positive))  # scales the URDF velocity limits

    def __check__(self) -> list[tuple[str, str]]:
        if self.security >= self.interval:
            return [("security", "must be smaller than 'interval'")]
        return []


@dataclass(frozen=True, kw_only=True)
class PostureTaskDefaults:
    """The FSM's always-present posture task (mc_rtc's FSM_posture)."""

    stiffness: float = field(default=1.0, metadata=check(non_negative))  # [1/s^2]
    damping: float | None = field(default=None, metadata=check(non_negative))  # [1/s]; None: 2 sqrt(stiffness)
    weight: float = field(default=10.0, metadata=check(non_negative))


@dataclass(frozen=True, kw_only=True)
class SolverConfig:
    """The ``solver:`` section of a scenario."""

    backend: Literal["native", "placo"] = "native"
    qp_solver: Literal["daqp", "quadprog", "proxqp", "osqp"] = "daqp"  # native backend only
    joint_limits: JointLimitsConfig = field(default_factory=JointLimitsConfig)
    torque_limits: bool = True  # torque mode (eq. 3.17–3.20)
    regularization: float = field(default=1e-6, metadata=check(non_negative))  # weight of ‖q̈‖²
    force_regularization: float = field(default=1e-5, metadata=check(non_negative))  # weight of ‖f‖² (torque)
    torque_cost: float = field(
        default=0.0, metadata=check(non_negative)
    )  # weight of ‖τ‖² (torque; PlaCo's default 1e-3)
    contact_stiffness: float = field(default=0.0, metadata=check(non_negative))  # [1/s^2] Baumgarte of new contacts
    contact_damping: float = field(default=0.0, metadata=check(non_negative))  # [1/s] Baumgarte of new contacts
    passivity_gain: float = field(default=1.0, metadata=check(non_negative))  # λ of eq. 3.21 [1/s] (10 chatters on pads at 5 ms)
    passivity_time_constant: float = field(default=0.05, metadata=check(non_negative))  # [s] α_r leaks to α (0: α_r = α + q̈ dt)
    base_bound: float = field(default=1e6, metadata=check(positive))  # |q̈_base| bound (eq. 3.9–3.10)
    posture: PostureTaskDefaults = field(default_factory=lambda: PostureTaskDefaults())  # the FSM's posture task
    fail_hold_ticks: int = field(default=10, metadata=check(positive))  # a failing QP holds the last command this many ticks, then on_fault
    max_failure_share: float = field(default=0.05, metadata=check(non_negative))  # QP failures (no qp_fail injected) above this share of ticks: a fault


__all__ = ["QP_SOLVERS", "ControlMode", "JointLimitsConfig", "PostureTaskDefaults", "SolverConfig"]
