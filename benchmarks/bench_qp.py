"""Time one whole-body QP solve: native (each qp_solver) against PlaCo, position and torque modes.

    python benchmarks/bench_qp.py [--ticks N] [--repeat R]

The problem is JVRC-1 standing (32 joints, nv = 38): posture (weight 1) + CoM moving 3 cm
(weight 100) + both feet in contact; torque mode adds the 12 wrench variables, friction
pyramids, CoP rectangles, the floating-base equation and torque limits. Each timed tick
updates the model on a slowly moving state (the QP is rebuilt every tick, as in the
controller) and calls ``QPSolver.solve()``; the figure is the best of ``--repeat`` runs of the
mean over ``--ticks`` ticks, so ratios are measured in the same run on the same machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fsm_balance.config.yaml_io import parse_yaml
from fsm_balance.robot.model import RobotModel
from fsm_balance.robot.module import load_robot_module
from fsm_balance.solver.config import SolverConfig
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.plugins import load_task_types
from fsm_balance.solver.qp import QPSolver
from fsm_balance.solver.task import build_task

VARIANTS = [("native", "daqp"), ("native", "quadprog"), ("native", "proxqp"), ("native", "osqp"), ("placo", "-")]


def _solver(model: RobotModel, backend: str, qp_solver: str, mode: str) -> QPSolver:
    types = load_task_types()
    config = SolverConfig(backend=backend, qp_solver=qp_solver if qp_solver != "-" else "daqp")  # type: ignore[arg-type]
    solver = QPSolver(model, config, control_mode=mode, dt=0.005)
    solver.add_task(build_task(types["posture"], "posture", parse_yaml("weight: 1\nstiffness: 10", "<bench>"), model))
    solver.add_task(
        build_task(
            types["com"],
            "com",
            parse_yaml("weight: 100\nstiffness: 20\nmove_com: [0.03, 0.0, -0.02]", "<bench>"),
            model,
        )
    )
    for foot in ("LeftFoot", "RightFoot"):
        solver.add_contact(Contact.at_current_pose(model, foot))
    return solver


def _time(model: RobotModel, solver: QPSolver, ticks: int, repeat: int) -> tuple[float, float, int]:
    """(best mean solve() [ms], best mean build_qp() [ms], failures)."""
    q0, v0 = model.q.copy(), np.zeros(model.nv)
    rng = np.random.default_rng(0)
    wiggle = rng.normal(0.0, 1.0, model.n_joints)
    best_solve = best_build = float("inf")
    for _ in range(repeat):
        solve_total = build_total = 0.0
        for k in range(ticks):
            q = q0.copy()
            q[7:] += 1e-3 * np.sin(0.05 * k) * wiggle
            model.update(q, v0)
            t0 = time.perf_counter()
            solver.solve()
            t1 = time.perf_counter()
            solver.build_qp()
            t2 = time.perf_counter()
            solve_total += t1 - t0
            build_total += t2 - t1
        best_solve = min(best_solve, solve_total / ticks * 1e3)
        best_build = min(best_build, build_total / ticks * 1e3)
    return best_solve, best_build, solver.failures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=200, help="ticks per timing run")
    parser.add_argument("--repeat", type=int, default=5, help="timing runs; the best is kept")
    args = parser.parse_args()
    module = load_robot_module("jvrc1")
    print(f"JVRC-1 standing, nv = 38, {args.ticks} ticks x {args.repeat} runs (best mean per solve)\n")
    header = f"{'mode':9s}{'backend':9s}{'qp_solver':11s}{'solve [ms]':>12s}{'build_qp [ms]':>15s}"
    print(header + f"{'x placo':>9s}{'failures':>10s}")
    for mode in ("position", "torque"):
        rows = []
        for backend, qp_solver in VARIANTS:
            model = RobotModel(module)
            solver = _solver(model, backend, qp_solver, mode)
            solver.solve()  # warm-up
            rows.append((backend, qp_solver, *_time(model, solver, args.ticks, args.repeat)))
        placo_ms = next(r[2] for r in rows if r[0] == "placo")
        for backend, qp_solver, solve_ms, build_ms, failures in rows:
            build = f"{build_ms:15.3f}" if backend == "native" else f"{'-':>15s}"
            print(
                f"{mode:9s}{backend:9s}{qp_solver:11s}{solve_ms:12.3f}{build}{solve_ms / placo_ms:9.2f}{failures:10d}"
            )
    print(
        "\nsolve() = model-side task/contact terms + matrices (native) or PlaCo updates + the QP solver + the"
        "\nresult (position mode: the static wrench distribution); build_qp() alone is the native matrices."
    )


if __name__ == "__main__":
    main()
