"""Shared helpers of the solver tests: random states, finite differences, a standing problem."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.config import SolverConfig
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.qp import QPSolver
from fsm_balance.solver.task import Task
from robot_helpers import FD_STEP, along, make_task, random_state  # noqa: F401  (re-exported to the solver tests)


def standing_solver(
    model: RobotModel,
    types: dict[str, type[Task]],
    com_offset: tuple[float, float, float] = (0.02, 0.01, -0.03),
    **config: Any,
) -> QPSolver:
    """JVRC-1 standing: posture + CoM (moved by ``com_offset``) + both feet in contact."""
    mode = config.pop("control_mode", "position")
    solver = QPSolver(model, SolverConfig(**config), control_mode=mode, dt=0.005)
    solver.add_task(make_task(types, "posture", "weight: 1.0\nstiffness: 10.0", model))
    dx, dy, dz = com_offset
    solver.add_task(make_task(types, "com", f"weight: 100.0\nstiffness: 20.0\nmove_com: [{dx}, {dy}, {dz}]", model))
    for foot in ("LeftFoot", "RightFoot"):
        solver.add_contact(Contact.at_current_pose(model, foot))
    return solver


def integrate(model: RobotModel, solver: QPSolver, steps: int, dt: float = 0.005) -> list[np.ndarray]:
    """Semi-implicit Euler on the QP's q̈ (the controller's position-mode loop); returns the qs."""
    q, v = model.q.copy(), model.v.copy()
    qs = []
    for _ in range(steps):
        result = solver.solve()
        assert result.success, result.message
        v = v + result.qdd * dt
        q = pin.integrate(model.model, q, v * dt)
        model.update(q, v)
        qs.append(q)
    return qs
