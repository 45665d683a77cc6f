"""Time the constrained balance law (eq. C.1–C.2) for two contacts (nx 36, nu 12), and measure it.

    python benchmarks/bench_constrained.py [--repeat R] [--threads N]

Timing: ``ConstrainedLqr.command`` on the states of the reduced-model run under a +x 180 N push
(every tick, the QP-active ones and the inactive ones reported apart), the per-linearisation
build, and the QP alone (``project``). Measurement: the plain and the constrained law on the
nonlinear two-foot model (``constrained_sim.py``) under +x 180 N, −x 125 N and +y 160 N pushes of
0.1 s at the CoM (compliant_standing.yaml's pushes): peak CoP beyond the sole edge, CoM peak,
normal-force range and split between the feet.
"""

from __future__ import annotations

import argparse
import os


def _args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timing repeats; the best is kept per state")
    parser.add_argument("--threads", type=int, default=1, help="BLAS threads (default 1)")
    return parser.parse_args()


ARGS = _args()
for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = str(ARGS.threads)  # before numpy loads BLAS

import time  # noqa: E402

import numpy as np  # noqa: E402

from fsm_balance.compliance import TradeOff, input_weights, lqr_solve, state_weights  # noqa: E402
from fsm_balance.compliance.constrained import ConstrainedConfig, ConstrainedLqr, ContactLimits, project  # noqa: E402
from fsm_balance.compliance.constrained_sim import Push, Trajectory, TwoFeet, simulate  # noqa: E402

HALF = (0.126, 0.05)  # JVRC-1 sole half extents [m]
LIMITS = ContactLimits(friction=0.7, half_extents=HALF, min_force=10.0)
Q = state_weights((1e6, 3e4, 300.0, 3000.0), [(2.7e7, 3.3e4, 1.1e4, 1.5e4)] * 2)  # compliant_standing
P = input_weights(0.7, 2)
PUSHES = {"+x 180 N": (180.0, 0.0, 0.0), "-x 125 N": (-125.0, 0.0, 0.0), "+y 160 N": (0.0, 160.0, 0.0)}


def _best(fn, repeat: int) -> float:
    """Best wall time of one call [s] over ``repeat`` calls."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def timing(model, tr, sol, law: ConstrainedLqr, states: np.ndarray) -> None:
    K = sol.K
    build = _best(lambda: ConstrainedLqr(model, sol, P, [LIMITS] * 2, tr), ARGS.repeat)
    per_state = []
    for x in states:
        u = -K @ x
        status = law.command(x, u).status
        t_cmd = _best(lambda: law.command(x, u), ARGS.repeat)
        c = law.constraint(x)
        t_qp = _best(lambda: project(law.H, c, u), ARGS.repeat)
        per_state.append((status, t_cmd, t_qp))
    print(f"build (per linearisation): {1e3 * build:.2f} ms; rows {law.rows.h.size}, nu {law.H.shape[0]}")
    for group in ("inactive", "optimal", "softened"):
        t = np.array([p[1] for p in per_state if p[0] == group])
        q = np.array([p[2] for p in per_state if p[0] == group])
        if t.size:
            print(f"command, {group:8s} ({t.size:3d} ticks): median {1e3 * np.median(t):.3f} ms, "
                  f"p99 {1e3 * np.percentile(t, 99):.3f} ms, max {1e3 * t.max():.3f} ms "
                  f"(of which the QP: median {1e3 * np.median(q):.3f} ms)")  # fmt: skip


def _row(name: str, run: Trajectory) -> str:
    cop = run.cop()
    beyond = np.maximum(np.abs(cop[..., 0]) - HALF[0], np.abs(cop[..., 1]) - HALF[1]).max()
    fz = run.wrench[..., 2]
    com = np.abs(run.x[:, 0:3]).max(axis=0)
    peak = 1e3 * np.abs(cop).max(axis=0)  # (n, 2) per foot [mm]
    feet = " ".join(f"{side} {x:.1f}/{y:.1f}" for side, (x, y) in zip("LR", peak))
    return (f"{name:12s} CoP beyond edge {1e3 * beyond:+7.1f} mm | |CoP| peak x/y {feet} mm"
            f" | CoM peak x/y/z "
            f"{1e3 * com[0]:5.1f} / {1e3 * com[1]:5.1f} / {1e3 * com[2]:5.1f} mm | f_z min {fz.min():6.1f} "
            f"max {fz.max():6.1f} N | split max {np.abs(fz[:, 0] - fz[:, 1]).max():6.1f} N")  # fmt: skip


def main() -> None:
    model = TwoFeet().model()
    tr = TradeOff(model)
    sol = lqr_solve(tr.A_y, tr.B_y, tr.Q_y(Q), P)
    law = ConstrainedLqr(model, sol, P, [LIMITS] * 2, tr)
    near_p = ConstrainedLqr(model, sol, P, [LIMITS] * 2, tr, config=ConstrainedConfig(cost_horizon=0.005))
    K = sol.K
    laws = {"plain": lambda x, _w: -K @ x, "constrained": lambda x, _w: law.command(x, -K @ x).u,
            "H ~ P": lambda x, _w: near_p.command(x, -K @ x).u}  # fmt: skip
    print("measurement: nonlinear two-foot reduced model, JVRC-1 geometry, 0.1 s pushes at the CoM, 1.5 s;")
    print("'H ~ P' is the constrained law with T = 5 ms in H (little of the value function's coupling)")
    runs = {}
    for name, force in PUSHES.items():
        print(name)
        for label, fn in laws.items():
            runs[name, label] = simulate(model, fn, Push(force))
            print("  " + _row(label, runs[name, label]))
    print("timing: states of the constrained +x 180 N run")
    timing(model, tr, sol, law, runs["+x 180 N", "constrained"].x)


if __name__ == "__main__":
    main()
