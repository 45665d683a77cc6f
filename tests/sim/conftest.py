"""Fixtures for the simulator tests: the JVRC-1 module, its pinocchio QP model and a levelled stance."""

from __future__ import annotations

import numpy as np
import pytest
from simhelpers import PinRobot

from fsm_balance.config.strict import defaults
from fsm_balance.robot.module import RobotModule, load_robot_module
from fsm_balance.sim.config import SimulationConfig


@pytest.fixture(scope="session")
def module() -> RobotModule:
    return load_robot_module("jvrc1")


@pytest.fixture(scope="session")
def pinrobot(module: RobotModule) -> PinRobot:
    return PinRobot(module)


@pytest.fixture(scope="session")
def q_stance(pinrobot: PinRobot) -> np.ndarray:
    return pinrobot.levelled_stance()


@pytest.fixture(scope="session")
def sim_cfg() -> SimulationConfig:
    return defaults(SimulationConfig)
