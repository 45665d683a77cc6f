"""Fixtures for the run-log tests: real headless runs, each logged once per session."""

from __future__ import annotations

import json

import pytest
from loghelpers import PUSH, ROOT, LoggedRun, logged_run


@pytest.fixture(scope="session")
def half_sitting_run(tmp_path_factory: pytest.TempPathFactory) -> LoggedRun:
    """2 s of half_sitting.yaml with one scripted push at 0.6 s."""
    return logged_run(tmp_path_factory.mktemp("half_sitting"), ROOT / "configs/half_sitting.yaml", 2.0,
                      [f"perturbations=[{json.dumps(PUSH)}]"])


@pytest.fixture(scope="session")
def balance_run(tmp_path_factory: pytest.TempPathFactory) -> LoggedRun:
    """1.5 s of compliant_standing.yaml: the balance state captures its reference and logs the LQR vectors."""
    return logged_run(tmp_path_factory.mktemp("balance"), ROOT / "configs/compliant_standing.yaml", 1.5, ["perturbations=[]"])


@pytest.fixture(scope="session")
def hand_on_table_run(tmp_path_factory: pytest.TempPathFactory) -> LoggedRun:
    """The flagship scenario through its backward push (~19 s simulated)."""
    return logged_run(tmp_path_factory.mktemp("hand_on_table"), ROOT / "configs/hand_on_table.yaml", 19.0, [])


@pytest.fixture(scope="session")
def half_sitting_full_rate_run(tmp_path_factory: pytest.TempPathFactory) -> LoggedRun:
    """The run of ``half_sitting_run`` with every series at every tick (``log.rate: null``)."""
    return logged_run(tmp_path_factory.mktemp("half_sitting_full"), ROOT / "configs/half_sitting.yaml", 2.0,
                      [f"perturbations=[{json.dumps(PUSH)}]", "log.rate=null"])


@pytest.fixture(scope="session")
def balance_full_rate_run(tmp_path_factory: pytest.TempPathFactory) -> LoggedRun:
    """The run of ``balance_run`` with every series at every tick (``log.rate: null``)."""
    return logged_run(tmp_path_factory.mktemp("balance_full"), ROOT / "configs/compliant_standing.yaml", 1.5,
                      ["perturbations=[]", "log.rate=null"])
