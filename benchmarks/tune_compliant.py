"""What tuning the compliant balance scenarios needs beyond ``fsm-balance sweep`` / ``tune``:

    python benchmarks/tune_compliant.py bound   [--config C] [--set k=v ...]   # analytic ankle-strategy bounds for the config's pushes
    python benchmarks/tune_compliant.py oracle  --dir=+x --values KP,.. --values KD,.. --values DMAX,.. --values N,.. \
                                                [--joints ankle|ankle_hip|'SUFFIX:gain,..'] [--jobs N | --ray auto]

``bound``: idealised ankle-strategy peaks (LIPM and rigid body, the CoP pinned at the sole edge)
with this robot's geometry and the scenario's pushes. ``oracle`` drives the simulator directly (no
QP, no model): an idealised ankle (or ankle + hip) strategy with ground-truth CoM feedback, the
best the same plant (pads, servos, push) allows; its grid runs on the sweep's executors.

The evaluations, sweeps, random search, coordinate descent, robustness screens and bisected push
limits this script used to do are ``fsm-balance run`` / ``sweep`` / ``tune`` commands, listed in
benchmarks/README.md with the score (``fsm_balance/sweep/score.py``).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
DEFAULT_CONFIG = REPO / "configs" / "compliant_standing.yaml"


def _single_push(direction: str, magnitude: float, body: str, at: float = 3.0) -> str:
    from fsm_balance.control.compare import parse_direction, push_override

    return push_override(body, [magnitude * a for a in parse_direction(direction)], at, 0.1)


def cmd_bound(a: argparse.Namespace) -> None:
    """Idealised ankle-strategy bounds (LIPM / rigid inverted pendulum with the CoP pinned at the
    sole edge from the first instant of the push) with this robot's geometry and the pushes."""
    import numpy as np
    import pinocchio as pin

    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller

    sc = load_scenario(a.config, a.set)
    ctl = Controller(sc)
    r = ctl.real
    m = r.mass
    com = r.com()
    feet = [r.frame_pose(s)[1] for s in ("LeftFoot", "RightFoot")]
    hx, hy = sc.module.surfaces["LeftFoot"].half_extents
    ground = float(np.mean([f[2] for f in feet]))
    h = float(com[2] - ground)
    pin.ccrba(r.model, r.data, r.q, r.v)
    Ig = r.data.Ig.inertia
    import mujoco

    sim = ctl.sim
    print(json.dumps({"mass": m, "com_height_above_soles": round(h, 4), "sole_half_extents": [hx, hy],
                      "feet_y": [round(float(f[1]), 4) for f in feet], "Ig_diag": np.round(np.diag(Ig), 3).tolist()}))
    g = 9.81
    for p in sc.config.perturbations:
        bid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, p.body)
        hp = float(sim.data.xipos[bid][2] - ground)  # the push acts at the body's CoM
        F = np.asarray(p.force, float)
        axis = 0 if abs(F[0]) > abs(F[1]) else 1
        Fm = abs(F[axis])
        sgn = 1.0 if F[axis] > 0 else -1.0
        if axis == 0:
            d = hx  # CoP at the toe/heel, CoM above the sole centre
            d += -sgn * float(np.mean([f[0] for f in feet]) - com[0])
            Icom = Ig[1, 1]
        else:
            d = max(abs(f[1] - com[1]) for f in feet) + hy  # CoP at the outer edge of the far sole
            Icom = Ig[0, 0]
        res = {"push": p.force, "body": p.body, "push_height": round(hp, 3), "impulse": Fm * p.duration,
               "push_moment_about_ground": round(Fm * hp, 1), "max_restoring_moment": round(m * g * d, 1), "edge_distance": round(d, 4)}
        for label, k_inertia, lever in (("lipm_push_at_com", 0.0, h), ("lipm_push_at_torso", 0.0, hp), ("rigid_pendulum", Icom, hp)):
            # m (h^2 + I/m) phi'' = m g h phi + F hp - m g d on the CoM angle phi = x / h (small angles)
            J = m * h * h + k_inertia
            w2 = m * g * h / J
            w = math.sqrt(w2)
            a0 = (Fm * lever - m * g * d) * h / J  # [m/s^2] on x during the push, at x = 0
            T = p.duration
            x1 = a0 / w2 * (math.cosh(w * T) - 1.0)
            v1 = a0 / w * math.sinh(w * T)
            a1 = -m * g * d * h / J  # after the push
            # x'' = w2 x + a1: max where v = 0 ; (x + a1/w2)^2 - (v/w)^2 = const
            c = -a1 / w2  # the "CoP-equivalent" point
            disc = (c - x1) ** 2 - (v1 / w) ** 2
            xmax = c - math.sqrt(disc) if disc >= 0 else math.inf
            res[label] = {"x_end_of_push_mm": round(1e3 * x1, 1), "v_end_of_push": round(v1, 3), "peak_mm": round(1e3 * xmax, 1) if math.isfinite(xmax) else "falls"}
        print(json.dumps(res))


def oracle_run(config: str, overrides: list[str], direction: str, magnitude: float, kp: float, kd: float, dmax: float,
               body: str | None = None, duration: float = 6.5, joints: str = "ankle") -> dict[str, Any]:
    """An idealised ankle strategy on the same plant (pads, servos, push): no QP, no model. All
    servos hold the initial stance; from the push on, both ankle pitch (x pushes) or roll (y
    pushes) references get the offset clip(kp e + kd v, +-dmax) [rad] from the ground-truth CoM
    error e [m] and velocity v [m/s] against the CoM just before the push. Returns the peak
    horizontal CoM error, the 3 mm settle time, CoP margins and lifted ticks."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    import numpy as np

    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.metrics import cop_in_surface, cop_margin
    from fsm_balance.sim.scene import joint_angles

    sc = load_scenario(config, overrides + [_single_push(direction, magnitude, body or "WAIST_R_S")])
    ctl = Controller(sc)
    sim = ctl.sim
    lay = sim.info.layout
    names = list(lay.joint_names)
    q0 = joint_angles(lay, ctl.q).copy()
    axis = 0 if direction[1] == "x" else 1
    presets = {"ankle": "ANKLE_P:1" if axis == 0 else "ANKLE_R:1", "ankle_hip": "ANKLE_P:1,HIP_P:-1" if axis == 0 else "ANKLE_R:1,HIP_R:1"}
    spec = [(k, float(v)) for k, v in (item.split(":") for item in presets.get(joints, joints).split(","))]  # joint-name suffix:gain
    idx, gains = [], []
    for i, n in enumerate(names):
        for suffix, g in spec:
            if n.endswith(suffix):
                idx.append(i)
                gains.append(g)
    sign = np.array(gains)
    n_sub = int(round(sc.config.timestep / sc.config.simulation.timestep))
    dt = sc.config.timestep
    half = {s: sc.module.surfaces[s].half_extents for s in ("LeftFoot", "RightFoot")}
    t, com0, peak, errs, margin, lifted = 0.0, None, 0.0, [], {s: 1.0 for s in half}, {s: 0 for s in half}
    while t < duration - 1e-9:
        obs = sim.observe()
        com, vel = obs.com, obs.com_velocity
        if t >= 2.9 and com0 is None:
            com0 = com.copy()
        target = q0.copy()
        if com0 is not None and t >= 3.0:
            e = com - com0
            # sign: a forward (+x) CoM error needs a toe-down ankle torque (+pitch), a +y one a left-edge-down one (-roll)
            s = 1.0 if axis == 0 else -1.0
            off = float(np.clip(s * (kp * e[axis] + kd * vel[axis]), -dmax, dmax))
            target[idx] += sign * off
            err = float(np.hypot(*e[:2]))
            peak = max(peak, err)
            errs.append((t, err))
            for srf, w in obs.wrenches.items():
                if srf in half:
                    lift = float(w[0][2]) < 5.0
                    lifted[srf] += int(lift)
                    margin[srf] = min(margin[srf], -max(half[srf]) if lift else cop_margin(cop_in_surface(w[0], w[1]), half[srf]))
        sim.set_joint_targets(target)
        sim.step(n_sub)
        t += dt
        if sim.stopped:
            break
    above = [i for i, (_, e) in enumerate(errs) if e >= 0.003]
    settle = None if not errs else (0.0 if not above else (errs[above[-1] + 1][0] - 3.0 if above[-1] + 1 < len(errs) else None))
    return {"dir": direction, "N": magnitude, "kp": kp, "kd": kd, "dmax": dmax, "joints": joints, "fell": bool(sim.stopped),
            "peak_mm": round(1e3 * peak, 1), "settle_s": None if settle is None else round(settle, 2),
            "cop_min_mm": {k[0]: round(1e3 * v, 1) for k, v in margin.items()}, "lifted": {k[0]: v for k, v in lifted.items()}}


def _oracle_worker(args: tuple) -> dict[str, Any]:
    try:
        return oracle_run(*args)
    except Exception as exc:  # one bad grid point must not end the grid
        return {"error": f"{type(exc).__name__}: {exc}", "args": [str(a) for a in args]}


def cmd_oracle(a: argparse.Namespace) -> None:
    from fsm_balance.sweep.executors import make_executor

    kps = [float(v) for v in (a.values[0] if a.values else "0,2,5,10").split(",")]
    kds = [float(v) for v in (a.values[1] if len(a.values) > 1 else "0,0.5,1").split(",")]
    dms = [float(v) for v in (a.values[2] if len(a.values) > 2 else "0.02,0.04,0.08").split(",")]
    mags = [float(v) for v in (a.values[3] if len(a.values) > 3 else "180").split(",")]
    jobs = [(a.config, a.set, a.dir, mg, kp, kd, dm, a.body, 6.5, a.joints) for mg, kp, kd, dm in itertools.product(mags, kps, kds, dms)]
    executor = make_executor(a.jobs, a.ray)
    results: list[dict[str, Any] | None] = [None] * len(jobs)
    try:
        for i, job in enumerate(jobs):
            executor.submit(_oracle_worker, job, i)
        while executor.pending():
            i, r = executor.next_done()
            results[i] = r
    finally:
        executor.close()
    for r in results:
        print(json.dumps(r), flush=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("cmd", choices=("bound", "oracle"))
    p.add_argument("--config", default=str(DEFAULT_CONFIG))
    p.add_argument("--set", action="append", default=[], help="dotted.path=value (fsm-balance --set)")
    p.add_argument("--values", action="append", default=[], help="oracle: KP, KD, DMAX [rad] and push [N] lists, in this order")
    p.add_argument("--dir", default="+x", help="oracle: push direction, +x, -x, +y or -y")
    p.add_argument("--body", default=None, help="oracle: pushed body (default WAIST_R_S)")
    p.add_argument("--joints", default="ankle", help="oracle: ankle | ankle_hip | 'SUFFIX:gain,...' (joint-name suffix, offset gain)")
    p.add_argument("--jobs", type=int, default=None, help="oracle: parallel processes (default: the core count)")
    p.add_argument("--ray", default=None, help="oracle: auto or HOST:PORT (as fsm-balance sweep --ray)")
    a = p.parse_args()
    {"bound": cmd_bound, "oracle": cmd_oracle}[a.cmd](a)


if __name__ == "__main__":
    main()
