"""The scenario file's top-level schema (frozen dataclasses, built strictly).

Keys: ``robot``, ``timestep``, ``simulation``, ``solver``, ``environment``, ``perturbations``,
``faults``, ``on_fault``, ``sensor_hold``,
``StatesPaths``, ``TasksPaths``, ``StepByStep``, ``init``, ``states``, ``configs``,
``transitions``, ``contacts``, ``balance``, ``log``, and the conditional sections ``robots`` / ``control_modes``. ``states``/``configs``/``transitions`` are validated by
:mod:`fsm_balance.fsm.loader` (they need the state registry); the rest is built here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from fsm_balance.config.strict import check, key, positive
from fsm_balance.faults.config import FaultConfig
from fsm_balance.fsm.state import ContactSpec
from fsm_balance.log.config import LogConfig
from fsm_balance.sim.config import EnvironmentConfig, PerturbationConfig, SimulationConfig
from fsm_balance.solver.qp import SolverConfig


@dataclass(frozen=True, kw_only=True)
class BalanceKeyConfig:
    """``balance:`` the persistent balance component (``fsm_balance/balance/component.py``), run by the
    controller from the first tick to the last under every state, like mc_rtc's stabilizer.

    ``state`` names a state definition of type ``CompliantBalance`` (checked at load time by the
    FSM loader): its config is the component's. ``enabled: false`` (or no ``balance`` key) turns it
    off; the FSM's balance states then run as states."""

    state: str | None = None  # a CompliantBalance state definition
    enabled: bool = True


@dataclass(frozen=True, kw_only=True)
class ScenarioConfig:
    robot: str = "jvrc1"
    timestep: float = field(default=0.005, metadata=check(positive))  # [s] control period
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    environment: EnvironmentConfig = field(default_factory=EnvironmentConfig)
    perturbations: tuple[PerturbationConfig, ...] = ()
    faults: tuple[FaultConfig, ...] = ()  # injected faults (fsm_balance/faults/config.py)
    on_fault: str | None = None  # the fallback state a fault that cannot be bridged forces (checked: it exists)
    sensor_hold: float = field(default=0.05, metadata=check(positive))  # [s] the observer bridges a bad F/T sample this long
    states_paths: tuple[str, ...] = field(default=(), metadata=key("StatesPaths"))
    tasks_paths: tuple[str, ...] = field(default=(), metadata=key("TasksPaths"))
    step_by_step: bool = field(default=False, metadata=key("StepByStep"))
    reset_postures: bool = field(default=True, metadata=key("ResetPostures"))
    init: str | None = None
    states: Any = None  # validated by fsm.loader
    configs: Any = None  # validated by fsm.loader
    transitions: Any = None  # validated by fsm.loader
    contacts: tuple[ContactSpec, ...] = ()
    balance: BalanceKeyConfig | None = None  # the persistent balance component; None: off
    log: LogConfig = field(default_factory=LogConfig)  # the run log's rates (fsm_balance/log/config.py)
    robots: Any = None  # per-robot sections, merged by the loader (``robots: {talos: {...}}``)
    control_modes: Any = None  # per-control-mode sections (``control_modes: {torque: {...}}``)

    def __check__(self) -> list[tuple[str, str]]:
        keys = [c.key for c in self.contacts]
        twice = sorted({k for k in keys if keys.count(k) > 1})
        if twice:
            return [("contacts", f"contact {twice[0][0]} / {twice[0][1]} is listed twice; list each contact once")]
        ratio = self.timestep / self.simulation.timestep
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            return [("timestep", f"the control period ({self.timestep} s) must be a multiple of simulation.timestep ({self.simulation.timestep} s)")]
        for oname, obj in self.environment.objects.items():
            message = self.simulation.unstable_timeconst(obj.contact_timeconst, "simulation.timestep")
            if message:
                return [("environment", f"objects.{oname}.contact_timeconst {message}")]
        if self.balance is not None and self.balance.enabled and self.balance.state is None:
            return [("balance", "name the balance's state definition: balance: {state: <a CompliantBalance state>}")]
        return []
