"""MuJoCo physics for fsm_balance: scene building (MjSpec), the simulator and its config sections.

``fsm_balance.sim.config`` is pure (no MuJoCo import) so scenarios validate before any physics
starts; ``scene`` and ``simulator`` import MuJoCo. Names are re-exported lazily for that reason.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "EnvironmentConfig": "config", "FallConfig": "config", "FloorConfig": "config", "ObjectConfig": "config",
    "PadConfig": "config", "PerturbationConfig": "config", "SimulationConfig": "config",
    "environment_surfaces": "config",
    "SceneInfo": "scene_info", "build_scene": "scene",
    "ImuReading": "simulator", "PadState": "simulator", "PushRecord": "simulator", "SimHealth": "simulator",
    "Simulator": "simulator", "SimState": "simulator", "Wrench": "simulator",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"fsm_balance.sim.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'fsm_balance.sim' has no attribute '{name}'")


__all__ = sorted(_EXPORTS)
