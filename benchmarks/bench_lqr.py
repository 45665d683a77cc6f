"""Time lqr_gain (structured doubling) against scipy's CARE/DARE at 36 and 48 states.

    python benchmarks/bench_lqr.py [--threads N] [--repeat R]

The problems are the thesis' reduced model (table 3.1) with 2 and 3 contacts, transformed by
the trade-off W = 0.75, with the Q and P of §3.2.2; the discrete form uses dt = 2 ms.
``--threads N`` pins the BLAS thread count (at n ≈ 50 extra threads mostly add contention);
by default the environment's setting is left alone.
"""

from __future__ import annotations

import argparse
import os
import sys


def _args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=None, help="BLAS threads (default: environment's)")
    parser.add_argument("--repeat", type=int, default=7, help="timing repeats; the best is kept")
    return parser.parse_args()


ARGS = _args()
if ARGS.threads is not None:
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(ARGS.threads)  # before numpy loads BLAS

import timeit  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402

from fsm_balance.compliance import (  # noqa: E402
    ContactModel,
    ReducedModel,
    TradeOff,
    clear_cache,
    input_weights,
    lqr_gain,
    lqr_solve,
    state_weights,
)
from fsm_balance.compliance.demo import GAINS, INERTIA, MASS, ORIENTATIONS, POSITIONS  # noqa: E402
from fsm_balance.compliance.wrench import equilibrium_wrenches  # noqa: E402

DT = 0.002  # [s]
Q_BLOCK = (1e4, 1.0, 300.0, 1.0)


def problem(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A_y, B_y, Q_y, P for the first n contacts of table 3.1."""
    forces, moments = equilibrium_wrenches(MASS, POSITIONS[:n])
    contacts = [
        ContactModel(position=p, orientation=R, Kfp=k[0], Kfd=k[1], Ktp=k[2], Ktd=k[3], force=f, moment=t)
        for p, R, k, f, t in zip(POSITIONS[:n], ORIENTATIONS[:n], GAINS[:n], forces, moments)
    ]
    tr = TradeOff(ReducedModel(MASS, INERTIA, contacts), [0.75] * n, [0.75] * n)
    return tr.A_y, tr.B_y, tr.Q_y(state_weights(Q_BLOCK, [Q_BLOCK] * n)), input_weights(1.0, n)


def best(fn: object, number: int) -> float:
    """Best mean time of one call [s] over ARGS.repeat batches of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=ARGS.repeat)) / number  # type: ignore[arg-type]


def scipy_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, P: np.ndarray, form: str) -> np.ndarray:
    if form == "continuous":
        return np.linalg.solve(P, B.T @ sla.solve_continuous_are(A, B, Q, P))
    Ad, Bd = np.eye(A.shape[0]) + A * DT, B * DT
    X = sla.solve_discrete_are(Ad, Bd, Q, P)
    return np.linalg.solve(P + Bd.T @ X @ Bd, Bd.T @ X @ Ad)


def main() -> int:
    threads = ARGS.threads if ARGS.threads is not None else os.environ.get("OPENBLAS_NUM_THREADS", "default")
    print(f"BLAS threads: {threads}; best of {ARGS.repeat}; discrete dt = {DT * 1e3:g} ms")
    print(f"{'states':>6} {'form':>10} {'ours [ms]':>10} {'scipy [ms]':>10} {'ratio':>7} {'iters':>5} "
          f"{'rel err':>9} {'cache hit [us]':>14}")  # fmt: skip
    for n in (2, 3):
        A, B, Q, P = problem(n)
        for form in ("continuous", "discrete"):
            dt = DT if form == "discrete" else None
            sol = lqr_solve(A, B, Q, P, form, dt, use_cache=False)  # type: ignore[arg-type]
            K_ref = scipy_gain(A, B, Q, P, form)
            ours = best(lambda: lqr_gain(A, B, Q, P, form, dt, use_cache=False), 10)  # type: ignore[arg-type]
            theirs = best(lambda: scipy_gain(A, B, Q, P, form), 5)
            clear_cache()
            lqr_gain(A, B, Q, P, form, dt)  # type: ignore[arg-type]
            hit = best(lambda: lqr_gain(A, B, Q, P, form, dt), 100)  # type: ignore[arg-type]
            err = np.linalg.norm(sol.K - K_ref) / np.linalg.norm(K_ref)
            print(f"{A.shape[0]:>6} {form:>10} {ours * 1e3:>10.3f} {theirs * 1e3:>10.3f} {theirs / ours:>6.1f}x "
                  f"{sol.iterations:>5} {err:>9.1e} {hit * 1e6:>14.1f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
