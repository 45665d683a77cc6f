"""MuJoCo physics for fsm_balance: scene building (MjSpec), the simulator and its config sections."""

from fsm_balance.sim.config import (
    EnvironmentConfig,
    FallConfig,
    FloorConfig,
    ObjectConfig,
    PadConfig,
    PerturbationConfig,
    SimulationConfig,
    environment_surfaces,
)
from fsm_balance.sim.scene import SceneInfo, build_scene
from fsm_balance.sim.simulator import ImuReading, PadState, PushRecord, SimHealth, Simulator, SimState, Wrench

__all__ = [
    "EnvironmentConfig",
    "FallConfig",
    "FloorConfig",
    "ImuReading",
    "ObjectConfig",
    "PadConfig",
    "PadState",
    "PerturbationConfig",
    "PushRecord",
    "SceneInfo",
    "SimHealth",
    "SimState",
    "SimulationConfig",
    "Simulator",
    "build_scene",
    "Wrench",
    "environment_surfaces",
]
