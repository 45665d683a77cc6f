"""Fixtures shared by the robot-level tests: the JVRC-1 module, a fresh QP model, the built-in task types;
and how the suite is spread over pytest-xdist workers (``addopts`` in pyproject.toml).

This file's folder is on ``sys.path`` (pytest's rootdir conftest), so ``robot_helpers`` is importable
from any test folder.
"""

from __future__ import annotations

import os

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


@pytest.hookimpl(optionalhook=True)  # an xdist hook: pytest without xdist ignores it
def pytest_xdist_auto_num_workers(config: pytest.Config) -> int | None:
    """``-n auto``: one worker per CPU this process may run on (its affinity: ``taskset`` and
    container CPU sets count, where psutil, xdist's default, counts the machine's physical cores);
    with a single CPU, ``-n 0``: no worker process, the tests run in pytest's own process.
    ``PYTEST_XDIST_AUTO_NUM_WORKERS`` still wins (None defers to xdist, which reads it)."""
    if os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        return None
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return cpus if cpus > 1 else 0


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Under ``--dist loadgroup`` every test file is one unit of work (one worker runs all of it),
    unless the file names a wider ``xdist_group``: module-scoped fixtures, which run whole scenarios
    once per module, are then computed once, as without xdist. (``loadscope`` would split a module's
    test classes over workers; ``loadfile`` ignores ``xdist_group``, which a few files need: files
    sharing a session-scoped run, tests that must not overlap.)"""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::", 1)[0]))
