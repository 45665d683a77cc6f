"""Fixtures for the simulator tests: a pinocchio QP model and a levelled stance (the module comes from tests/conftest.py)."""

from __future__ import annotations

import numpy as np
import pytest
from simhelpers import PinRobot

from fsm_balance.config.strict import defaults
from fsm_balance.robot.module import RobotModule
from fsm_balance.sim.config import SimulationConfig


@pytest.fixture(scope="session")
def pinrobot(module: RobotModule) -> PinRobot:
    return PinRobot(module)


@pytest.fixture(scope="session")
def q_stance(pinrobot: PinRobot) -> np.ndarray:
    return pinrobot.levelled_stance()


@pytest.fixture(scope="session")
def sim_cfg() -> SimulationConfig:
    return defaults(SimulationConfig)
