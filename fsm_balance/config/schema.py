"""The scenario file's top-level schema (frozen dataclasses, built strictly).

Keys: ``robot``, ``timestep``, ``simulation``, ``solver``, ``environment``, ``perturbations``,
``StatesPaths``, ``TasksPaths``, ``StepByStep``, ``init``, ``states``, ``configs``,
``transitions``, ``contacts``. ``states``/``configs``/``transitions`` are validated by
:mod:`fsm_balance.fsm.loader` (they need the state registry); the rest is built here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from fsm_balance.config.strict import check, key, non_negative, positive
from fsm_balance.fsm.state import ContactSpec
from fsm_balance.sim.config import EnvironmentConfig, PerturbationConfig, SimulationConfig


@dataclass(frozen=True, kw_only=True)
class PostureTaskDefaults:
    """The FSM's always-present posture task (mc_rtc's FSM_posture)."""

    stiffness: float = field(default=1.0, metadata=check(non_negative))  # [1/s^2]
    damping: float | None = field(default=None, metadata=check(non_negative))  # [1/s]; None: 2 sqrt(stiffness)
    weight: float = field(default=10.0, metadata=check(non_negative))


@dataclass(frozen=True, kw_only=True)
class JointLimitsConfig:
    """Velocity-damper joint limits (thesis eq. 3.9-3.14)."""

    enabled: bool = True
    damper: float = field(default=0.5, metadata=check(positive))  # zeta [-], velocity damper gain
    interval: float = field(default=0.1, metadata=check(positive))  # q_i as a fraction of the range
    security: float = field(default=0.01, metadata=check(non_negative))  # q_s as a fraction of the range
    velocity_scale: float = field(default=1.0, metadata=check(positive))  # scales the URDF velocity limits


@dataclass(frozen=True, kw_only=True)
class SolverConfig:
    backend: Literal["native", "placo"] = "native"
    qp_solver: Literal["daqp", "quadprog", "proxqp", "osqp"] = "daqp"
    posture: PostureTaskDefaults = field(default_factory=PostureTaskDefaults)
    joint_limits: JointLimitsConfig = field(default_factory=JointLimitsConfig)
    torque_limits: bool = True  # torque mode only
    regularization: float = field(default=1e-6, metadata=check(non_negative))  # on joint accelerations
    contact_stiffness: float = field(default=0.0, metadata=check(non_negative))  # [1/s^2] Baumgarte feedback on contact drift
    contact_damping: float = field(default=0.0, metadata=check(non_negative))  # [1/s]


@dataclass(frozen=True, kw_only=True)
class ScenarioConfig:
    robot: str = "jvrc1"
    timestep: float = field(default=0.005, metadata=check(positive))  # [s] control period
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    environment: EnvironmentConfig = field(default_factory=EnvironmentConfig)
    perturbations: tuple[PerturbationConfig, ...] = ()
    states_paths: tuple[str, ...] = field(default=(), metadata=key("StatesPaths"))
    tasks_paths: tuple[str, ...] = field(default=(), metadata=key("TasksPaths"))
    step_by_step: bool = field(default=False, metadata=key("StepByStep"))
    reset_postures: bool = field(default=True, metadata=key("ResetPostures"))
    init: str | None = None
    states: Any = None  # validated by fsm.loader
    configs: Any = None  # validated by fsm.loader
    transitions: Any = None  # validated by fsm.loader
    contacts: tuple[ContactSpec, ...] = ()

    def __check__(self) -> list[tuple[str, str]]:
        ratio = self.timestep / self.simulation.timestep
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            return [("timestep", f"the control period ({self.timestep} s) must be a multiple of simulation.timestep ({self.simulation.timestep} s)")]
        return []
