"""Helpers shared by the task and solver tests: random states, the path q(t) = q ⊕ t v, tasks from YAML."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from fsm_balance.config.yaml_io import parse_yaml
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import Task, build_task

FD_STEP = 1e-6  # [s] central-difference step along q(t) = q ⊕ t v


def random_state(model: RobotModel, rng: np.random.Generator, speed: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """A random base pose, joints inside their limits, and a random velocity."""
    q = model.half_sitting_q()
    q[:3] = rng.normal(0.0, 0.3, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    lo, hi = model.lower_position_limit, model.upper_position_limit
    q[7:] = lo + (hi - lo) * rng.uniform(0.2, 0.8, model.n_joints)
    return q, rng.normal(0.0, speed, model.nv)


def along(model: RobotModel, q: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
    """q(t) = q ⊕ t v (constant v: the path's velocity is v, its acceleration 0)."""
    return pin.integrate(model.model, q, v * t)


def make_task(types: dict[str, type[Task]], type_name: str, yaml: str, model: RobotModel, name: str | None = None) -> Task:
    """A task of ``type_name`` built strictly from YAML text (named after its type by default)."""
    return build_task(types[type_name], name or type_name, parse_yaml(yaml, f"<{type_name}>"), model)


def run_summary(tmp_path: Path, config: Path, duration: float, *overrides: str, timeout: float = 600.0) -> dict[str, Any]:
    """``fsm-balance run CONFIG --headless`` in a subprocess for ``duration`` [s] with each
    override as ``--set``; asserts exit 0 and returns the summary JSON."""
    summary = tmp_path / "out.json"
    args = [sys.executable, "-m", "fsm_balance.cli", "run", str(config), "--headless", "--duration",
            str(duration), "--summary", str(summary), "--no-log"]
    for o in overrides:
        args += ["--set", o]
    proc = subprocess.run(args, check=False, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stderr
    return json.loads(summary.read_text())
