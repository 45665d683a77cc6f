"""Fixtures shared by the robot-level tests: the JVRC-1 module, a fresh QP model, the built-in task types.

This file's folder is on ``sys.path`` (pytest's rootdir conftest), so ``robot_helpers`` is importable
from any test folder.
"""

from __future__ import annotations

import pytest

from fsm_balance.robot.model import RobotModel
from fsm_balance.robot.module import RobotModule, load_robot_module
from fsm_balance.solver.plugins import load_task_types
from fsm_balance.solver.task import Task


@pytest.fixture(scope="session")
def module() -> RobotModule:
    return load_robot_module("jvrc1")


@pytest.fixture
def model(module: RobotModule) -> RobotModel:
    return RobotModel(module)


@pytest.fixture(scope="session")
def task_types() -> dict[str, type[Task]]:
    return load_task_types()
