"""Shared by the run-log tests: the logged runs and what they were run with."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest

from fsm_balance.control.runner import RunOptions, run_scenario

ROOT = Path(__file__).resolve().parents[2]
DT = 0.005  # [s] control period of the configs
PUSH = {"at": 0.6, "body": "WAIST_R_S", "force": [40.0, 0.0, 0.0], "duration": 0.1}  # [s], [N]: a nudge it survives
# The files that use conftest.py's session-scoped runs share one xdist group: one worker runs them
# all, so each run is simulated once (tests/conftest.py otherwise makes each file its own group).
SHARES_THE_LOGGED_RUNS = pytest.mark.xdist_group("logged_runs")


@dataclass
class LoggedRun:
    rrd: Path
    summary: dict
    config: Path


def logged_run(tmp: Path, config: Path, duration: float, overrides: list[str]) -> LoggedRun:
    """Run ``config`` headless for ``duration`` [s] through the runner, with its .rrd and summary in ``tmp``."""
    rrd = tmp / "run.rrd"
    summary = tmp / "summary.json"
    code = run_scenario(RunOptions(config=config, overrides=overrides, headless=True, duration=duration, summary=summary, log=rrd))
    assert code == 0
    return LoggedRun(rrd, json.loads(summary.read_text()), config)
