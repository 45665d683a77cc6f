"""reduced-demo: thesis §3.2.2 on the NONLINEAR reduced model, with and without force feedback.

Setup (table 3.1): m = 101 kg, I = diag(270, 212, 70) kg m², three non-coplanar contacts,
contact 2 rotated 30° about x. The reference wrench is the minimum-norm equilibrium
distribution (``equilibrium_wrenches``). The controller's four gains are 10 % below the
simulated environment's; Q, P as in §3.2.2; continuous LQR; runs with W = 0 and W = 0.75.

Where the environment's springs rest (the choice that makes the modelling error matter):
the controller derives its rest pose from the reference wrench and ITS gains,
p_r = p_c* + Kfp_ctrl⁻¹ f*, R_r from −Ktp_ctrl Θ(R_c* R_rᵀ) = t*. The simulated environment
has its springs rest at that SAME pose: the geometry of the surfaces is known, only their
compliance is misestimated. (Resting them at p_c* + Kfp_env⁻¹ f* instead would make x* an
exact equilibrium of the true system and hide the error completely.) At the reference
kinematics the environment then pushes with Kfp_env Kfp_ctrl⁻¹ f* ≈ 1.11 f*, so the closed
loop settles at a nearby state where the true wrenches balance gravity: with W = 0 the
controller, trusting its model, keeps the kinematics near x* and leaves a steady wrench error;
with W > 0 the measured wrench enters y and the error shrinks.

Initial condition: the CoM is pushed 10 cm along x while the contacts stay where they are in
the world (so their CoM-frame positions are 10 cm off too). The measured wrench fed to z is
the simulated environment's. Integration: fixed-step RK4.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fsm_balance.compliance.lqr import lqr_gain
from fsm_balance.compliance.model import ContactModel, ReducedModel
from fsm_balance.compliance.so3 import Array, rot_x
from fsm_balance.compliance.tradeoff import TradeOff
from fsm_balance.compliance.weights import input_weights, state_weights
from fsm_balance.compliance.wrench import equilibrium_wrenches, z_delta_from_wrenches_on_robot

MASS = 101.0  # [kg]
INERTIA = np.diag([270.0, 212.0, 70.0])  # [kg m^2]
POSITIONS = ((0.0, -0.1, -0.9), (0.0, 0.1, -0.7), (0.2, 0.0, -0.4))  # CoM frame [m]
ORIENTATIONS = (np.eye(3), rot_x(np.deg2rad(30.0)), np.eye(3))
GAINS = ((4e4, 1500.0, 800.0, 50.0), (3.5e4, 1200.0, 750.0, 45.0), (3e4, 1000.0, 700.0, 40.0))  # Kfp Kfd Ktp Ktd
MODEL_ERROR = 0.9  # controller gains = 0.9 x environment gains
PUSH = np.array([0.1, 0.0, 0.0])  # initial CoM displacement [m]
Q_BLOCK = (1e4, 1.0, 300.0, 1.0)
THESIS = {"force_error_N": 10.53, "moment_error_Nm": 0.73}
WATCHED = 1  # contact 2 (0-based index)


def build_models(model_error: float = MODEL_ERROR) -> tuple[ReducedModel, ReducedModel]:
    """(controller's model, simulated environment) sharing reference state and rest poses."""
    forces, moments = equilibrium_wrenches(MASS, POSITIONS)  # base at identity: lever arms = positions
    ctrl = ReducedModel(MASS, INERTIA, [
        ContactModel(position=p, orientation=R, Kfp=model_error * k[0], Kfd=model_error * k[1],
                     Ktp=model_error * k[2], Ktd=model_error * k[3], force=f, moment=t, name=f"contact{i + 1}")
        for i, (p, R, k, f, t) in enumerate(zip(POSITIONS, ORIENTATIONS, GAINS, forces, moments))
    ])  # fmt: skip
    # Same rest pose as the controller's, stiffer springs: the environment's wrench at x* is
    # K_env K_ctrl⁻¹ w*, and giving that as its "reference wrench" reproduces the rest pose exactly.
    env = ReducedModel(MASS, INERTIA, [
        ContactModel(position=p, orientation=R, Kfp=k[0], Kfd=k[1], Ktp=k[2], Ktd=k[3],
                     force=k[0] * (c.Kfp_inv @ c.force), moment=k[2] * (c.Ktp_pinv @ c.moment), name=c.name)
        for p, R, k, c in zip(POSITIONS, ORIENTATIONS, GAINS, ctrl.contacts)
    ])  # fmt: skip
    return ctrl, env


@dataclass(frozen=True)
class Run:
    """One closed-loop simulation: time [s], error state, wrench error on the robot (world)."""

    w: float
    t: Array
    x: Array  # (k, nx) error state
    force_error: Array  # (k, n, 3) measured − reference force [N]
    moment_error: Array  # (k, n, 3) measured − reference moment [N m]


def simulate(ctrl: ReducedModel, env: ReducedModel, w: float, duration: float, dt: float) -> Run:
    """RK4 of the environment under u = −K_y y, y from the true state and measured wrenches."""
    n = ctrl.n_contacts
    tr = TradeOff(ctrl, [w] * n, [w] * n)
    Q = state_weights(Q_BLOCK, [Q_BLOCK] * n)
    K = lqr_gain(tr.A_y, tr.B_y, tr.Q_y(Q), input_weights(1.0, n), form="continuous")
    f_ref, t_ref = ctrl.reference_wrenches()

    def rhs(x: Array) -> tuple[Array, Array, Array]:
        s = env.state(x)
        forces, moments = env.wrenches_at(s)  # the "measured" wrench: the true environment's
        u = -K @ tr.y(x, z_delta_from_wrenches_on_robot(ctrl, s.R, forces, moments))
        return env.rates(s, forces, moments, u), forces, moments

    steps = int(round(duration / dt))
    x = np.zeros(ctrl.nx)
    x[0:3] = PUSH
    for i in range(n):
        x[12 + 12 * i : 15 + 12 * i] = -ctrl.base_orientation.T @ PUSH  # contacts stay put in the world
    xs = np.empty((steps + 1, ctrl.nx))
    fe = np.empty((steps + 1, n, 3))
    me = np.empty((steps + 1, n, 3))
    for k in range(steps + 1):
        k1, f, m = rhs(x)
        xs[k], fe[k], me[k] = x, f - f_ref, m - t_ref
        if k == steps:
            break
        k2 = rhs(x + 0.5 * dt * k1)[0]
        k3 = rhs(x + 0.5 * dt * k2)[0]
        k4 = rhs(x + dt * k3)[0]
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return Run(w=w, t=np.arange(steps + 1) * dt, x=xs, force_error=fe, moment_error=me)


def summary(run: Run) -> dict[str, float]:
    """Final errors of one run (contact 2 = the thesis' watched contact)."""
    o = 12 + 12 * WATCHED
    return {
        "com_error_final_m": float(np.linalg.norm(run.x[-1, 0:3])),
        "com_error_x_final_m": float(run.x[-1, 0]),
        "contact2_position_error_x_final_m": float(run.x[-1, o]),
        "contact2_force_error_N": float(np.linalg.norm(run.force_error[-1, WATCHED])),
        "contact2_force_error_z_N": float(run.force_error[-1, WATCHED, 2]),
        "contact2_moment_error_Nm": float(np.linalg.norm(run.moment_error[-1, WATCHED])),
        "contact2_moment_error_x_Nm": float(run.moment_error[-1, WATCHED, 0]),
    }


def write_figures(runs: list[Run], out_dir: Path) -> list[str]:
    """Four PNGs (CoM x, contact-2 x, contact-2 force z, contact-2 moment x), both runs on each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    o = 12 + 12 * WATCHED
    panels = [
        ("com_x_error.png", "CoM position error (x)", "[m]", lambda r: r.x[:, 0]),
        ("contact2_x_error.png", "Contact 2 position error in the CoM frame (x)", "[m]", lambda r: r.x[:, o]),
        ("contact2_force_z_error.png", "Contact 2 force error (z)", "[N]", lambda r: r.force_error[:, WATCHED, 2]),
        ("contact2_moment_x_error.png", "Contact 2 moment error (x)", "[N m]", lambda r: r.moment_error[:, WATCHED, 0]),
    ]
    paths = []
    for name, title, unit, series in panels:
        fig, ax = plt.subplots(figsize=(7, 4))
        for r in runs:
            ax.plot(r.t, series(r), label=f"W = {r.w:g}")
        ax.set(title=title, xlabel="time [s]", ylabel=f"error {unit}")
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out_dir / name, dpi=120)
        plt.close(fig)
        paths.append(str(out_dir / name))
    return paths


def run_demo(out_dir: Path | None = None, duration: float = 10.0, dt: float = 0.002) -> dict:
    """Both runs; returns their final errors (and figure paths when ``out_dir`` is given)."""
    ctrl, env = build_models()
    runs = [simulate(ctrl, env, w, duration, dt) for w in (0.0, 0.75)]
    result: dict = {
        "duration_s": duration,
        "dt_s": dt,
        "runs": {f"W={r.w:g}": summary(r) for r in runs},
        "thesis_W=0": THESIS,
    }
    if out_dir is not None:
        result["figures"] = write_figures(runs, Path(out_dir))
    return result


def _report(result: dict) -> str:
    lines = [f"reduced-demo: thesis §3.2.2, nonlinear reduced model, {result['duration_s']:g} s RK4"]
    for name, s in result["runs"].items():
        lines.append(
            f"  {name:7s} CoM error {1e3 * s['com_error_final_m']:.3f} mm | contact 2 force error "
            f"{s['contact2_force_error_N']:.3f} N (z {s['contact2_force_error_z_N']:+.3f}) | moment error "
            f"{s['contact2_moment_error_Nm']:.3f} N m (x {s['contact2_moment_error_x_Nm']:+.3f})"
        )
    lines.append(f"  thesis  W=0: {THESIS['force_error_N']} N / {THESIS['moment_error_Nm']} N m; W=0.75: ~0")
    lines += [f"  figure {p}" for p in result.get("figures", [])]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """CLI: ``reduced-demo [--json] [--out DIR] [--duration S]``."""
    parser = argparse.ArgumentParser(prog="reduced-demo", description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the final errors as one JSON object")
    parser.add_argument("--out", type=Path, default=None, help="write the four PNG figures into DIR")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s] (default 10)")
    args = parser.parse_args(argv)
    if not args.duration > 0.0:
        parser.error("--duration must be positive")
    result = run_demo(args.out, duration=args.duration)
    print(json.dumps(result, indent=2) if args.json else _report(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
