"""Tuning tool for the compliant balance scenarios: evaluate, sweep, search, bisect push limits, bound.

    python benchmarks/tune_compliant.py eval    [--config C] [--set k=v ...] [--duration 12] [--trace t.npy] [--json s.json]
    python benchmarks/tune_compliant.py sweep   --param P --values v1,v2 [--param P2 --values ...]   # grid
    python benchmarks/tune_compliant.py descent --around '{"Q.com.position": 1e6, ...}' [--modes position,torque] [--step 1.7]
    python benchmarks/tune_compliant.py search  [--around JSON --spread 0.3] --n 40 --out r.jsonl   # random search
    python benchmarks/tune_compliant.py robust  --around JSON [--factor 2]   # gains x/÷2, W ±0.1, belief x/÷1.5, pushes x0.9/1.1
    python benchmarks/tune_compliant.py bisect  --dir=+x|-x|+y|-y [--criterion survive|clean|both] [--lo 20 --hi 400 --tol 5] [--body B]
    python benchmarks/tune_compliant.py bound   [--config C]   # analytic ankle-strategy bounds for the config's pushes
    python benchmarks/tune_compliant.py oracle  --dir=+x --values KP,.. --values KD,.. --values DMAX,.. --values N,.. [--joints ankle|ankle_hip|'SUFFIX:gain,..']

Runs are in-process (``load_scenario`` + ``Controller.tick``: the loop and summary of
``fsm-balance run --headless --duration D``), at most ``--jobs`` (default 2) at once.
``--param`` / ``--around`` keys without a leading ``states.``/``robots.``/``solver.``/... are relative
to ``--state`` (default ``states.Compliant``), e.g. ``Q.com.velocity``. ``--values`` splits on commas
outside [] and {}, so YAML lists/maps can be swept. Push limits are bisected on one 0.1 s push at
t = 3 s in a 7 s run (two probes per round, in thirds). "clean" = no fall, com_error_max <= 2 cm,
CoP strictly inside both soles, no lifted tick. ``score`` (lower is better; weights via
``--weights``): sum of push peaks [mm] + settle-time, lifted-tick, friction and CoP-margin penalties
(see :func:`score`); a fall scores 1e6. ``oracle`` drives the simulator directly (no QP, no model):
an idealised ankle (or ankle + hip) strategy with ground-truth CoM feedback, the best the same
plant (pads, servos, push) allows. Notes and results: benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import multiprocessing as mp
import os
import sys
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
DEFAULT_CONFIG = REPO / "configs" / "compliant_standing.yaml"
TOP_KEYS = ("states.", "robots.", "solver.", "simulation.", "environment.", "perturbations", "robot", "timestep", "contacts", "transitions", "configs.")


# ---------------------------------------------------------------------------------------- runs
def run_once(config: str, overrides: list[str], duration: float, trace: bool = False) -> dict[str, Any]:
    """One headless run (the runner's loop); the summary plus optional per-tick traces."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    import numpy as np

    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.runner import summary_of

    scenario = load_scenario(config, overrides)
    ctl = Controller(scenario)
    rows: list[list[float]] = []
    import time as _t

    wall0 = _t.perf_counter()
    while ctl.time < duration - 1e-9:
        ctl.tick()
        if trace:
            com = ctl.real.com()
            ref = ctl.com_reference if ctl.com_reference is not None else com
            row = [ctl.time, com[0] - ref[0], com[1] - ref[1], com[2] - ref[2]]
            for s in ("LeftFoot", "RightFoot"):
                st = ctl.contact_samples.get(s)
                row += [math.nan] * 4 if st is None else [*st.cop, st.normal_force, st.friction_ratio]
            rows.append(row)
        if ctl.sim_fell:
            ctl.status = ctl.sim_status
            break
    else:
        ctl.status = "completed"
    s = summary_of(ctl, _t.perf_counter() - wall0)
    s = json.loads(json.dumps(s, default=float).replace("Infinity", "1e309"))
    if trace:
        s["_trace"] = np.array(rows)
    return s


def _worker(args: tuple[str, list[str], float, bool]) -> dict[str, Any]:
    try:
        return run_once(*args)
    except Exception as exc:  # a config error must not kill a sweep
        return {"error": f"{type(exc).__name__}: {exc}", "fell": True, "overrides": args[1]}


def run_many(jobs: list[tuple[str, list[str], float, bool]], n: int = 2) -> list[dict[str, Any]]:
    if n <= 1 or len(jobs) == 1:
        return [_worker(j) for j in jobs]
    with mp.get_context("fork").Pool(n, maxtasksperchild=4) as pool:
        return pool.map(_worker, jobs, chunksize=1)


# -------------------------------------------------------------------------------------- metrics
def brief(s: dict[str, Any]) -> dict[str, Any]:
    """The fields that matter, compact (mm, s)."""
    if "error" in s:
        return {"error": s["error"]}
    c = s.get("contacts", {})
    fr = s.get("friction_ratio_max")
    out = {
        "fell": s["fell"],
        "t": s["sim_time"],
        "com_max_mm": None if s["com_error_max"] is None else round(1e3 * s["com_error_max"], 1),
        "peaks_mm": [round(1e3 * p["com_error_peak"], 1) for p in s["push_recovery"]],
        "settle_s": [None if p["settle_time"] is None else round(p["settle_time"], 2) for p in s["push_recovery"]],
        "cop_min_mm": {k[0]: None if v["cop_margin_min"] is None else round(1e3 * v["cop_margin_min"], 1) for k, v in c.items()},
        "lifted": {k[0]: v["lifted_ticks"] for k, v in c.items()},
        "fric": None if fr is None or fr > 1e300 else round(fr, 3),
        "final_mm": None if s["com_error_final"] is None else round(1e3 * s["com_error_final"], 2),
        "qp_fail": s["qp_failures"],
    }
    if s["fell"]:
        out["status"] = s["status"]
    return out


WEIGHTS = {"settle": 10.0, "lift": 3.0, "fric": 100.0, "cop": 2.0}  # see score(); --weights overrides


def score(s: dict[str, Any], n_pushes: int = 3) -> float:
    """Lower is better: sum of push peaks [mm] + settle [s]: 2 per s and ``settle`` per s past 2 s
    (never settling counts 3 s) + ``lift`` per lifted tick + ``fric`` per unit of friction ratio
    over 0.3 (50 if unbounded) + ``cop`` per mm of CoP margin under 5 mm; a fall scores 1e6."""
    w = WEIGHTS
    if "error" in s or s["fell"]:
        return 1e6
    pr = s["push_recovery"]
    J = sum(1e3 * p["com_error_peak"] for p in pr)
    for p in pr:
        st = p["settle_time"]
        J += w["settle"] * (3.0 if st is None else max(0.0, st - 2.0)) + 2.0 * (3.0 if st is None else st)
    J += 100.0 * (n_pushes - len(pr))
    for v in s["contacts"].values():
        m = v["cop_margin_min"]
        if m is not None and m < 0.005:
            J += w["cop"] * 1e3 * (0.005 - m)
        J += w["lift"] * v["lifted_ticks"]
    fr = s.get("friction_ratio_max")
    if fr is None or fr > 0.3:
        J += 50.0 if fr is None or fr > 1e300 else w["fric"] * (fr - 0.3)
    return J


def clean(s: dict[str, Any], limit: float = 0.02) -> bool:
    if "error" in s or s["fell"] or s["com_error_max"] is None:
        return False
    if s["com_error_max"] > limit:
        return False
    return all(v["cop_margin_min"] is not None and v["cop_margin_min"] > 0 and v["lifted_ticks"] == 0 for v in s["contacts"].values())


# ---------------------------------------------------------------------------------------- CLI
def _split(values: str) -> list[str]:
    """Split on commas outside [] / {} (so YAML lists and maps can be swept)."""
    out, depth, cur = [], 0, ""
    for ch in values:
        depth += ch in "[{"
        depth -= ch in "]}"
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    return out + [cur]


def _expand(param: str, state: str) -> str:
    return param if param.startswith(TOP_KEYS) else f"{state}.{param}"


def _single_push(direction: str, magnitude: float, body: str, at: float = 3.0) -> str:
    axis = {"x": 0, "y": 1, "z": 2}[direction[1]]
    f = [0.0, 0.0, 0.0]
    f[axis] = magnitude if direction[0] == "+" else -magnitude
    return f"perturbations=[{{at: {at}, body: {body}, force: [{f[0]}, {f[1]}, {f[2]}], duration: 0.1}}]"


def _first_body(config: str, overrides: list[str]) -> str:
    from fsm_balance.config.loader import load_scenario

    sc = load_scenario(config, overrides)
    return sc.config.perturbations[0].body if sc.config.perturbations else sc.module.config.torso_body


def cmd_eval(a: argparse.Namespace) -> None:
    s = run_many([(a.config, a.set, a.duration, bool(a.trace))], 1)[0]
    if a.trace and "_trace" in s:
        import numpy as np

        np.save(a.trace, s.pop("_trace"))
    if a.json:
        Path(a.json).write_text(json.dumps(s, indent=1, default=float))
    b = brief(s)
    b["score"] = round(score(s), 1)
    print(json.dumps(b))


def cmd_sweep(a: argparse.Namespace) -> None:
    params = [_expand(p, a.state) for p in a.param]
    grids = [_split(v) for v in a.values]
    if len(params) != len(grids):
        sys.exit("one --values per --param")
    combos = list(itertools.product(*grids))
    jobs = [(a.config, a.set + [f"{p}={v}" for p, v in zip(params, combo)], a.duration, False) for combo in combos]
    results = run_many(jobs, a.jobs)
    rows = []
    for combo, s in zip(combos, results):
        b = brief(s)
        b["score"] = round(score(s), 1)
        rows.append((b["score"], combo, b))
        print(json.dumps({"set": dict(zip(a.param, combo)), **b}), flush=True)
    best = min(rows, key=lambda r: r[0])
    print("BEST", json.dumps({"set": dict(zip(a.param, best[1])), "score": best[0]}))


def cmd_bisect(a: argparse.Namespace) -> None:
    body = a.body or _first_body(a.config, a.set)
    crits = ("survive", "clean") if a.criterion == "both" else (a.criterion,)
    cache: dict[float, dict[str, Any]] = {}

    def probe(ms: list[float]) -> None:
        todo = [m for m in ms if m not in cache]
        res = run_many([(a.config, a.set + [_single_push(a.dir, m, body)], a.duration, False) for m in todo], a.jobs)
        for m, s in zip(todo, res):
            cache[m] = s
            b = brief(s)
            print(json.dumps({"dir": a.dir, "N": m, "survive": not s["fell"], "clean": clean(s), **b}), flush=True)

    out = {}
    for crit in crits:
        ok = (lambda s: not s["fell"]) if crit == "survive" else clean
        lo, hi = a.lo, a.hi
        probe([lo, hi])
        if not ok(cache[lo]):
            out[crit] = f"< {lo}"
            continue
        if ok(cache[hi]):
            out[crit] = f">= {hi}"
            continue
        while hi - lo > 2 * a.tol:  # two probes per round when two jobs run: split in thirds
            if a.jobs >= 2:
                m1, m2 = lo + (hi - lo) / 3, lo + 2 * (hi - lo) / 3
                m1, m2 = round(m1, 1), round(m2, 1)
                probe([m1, m2])
                if not ok(cache[m1]):
                    hi = m1
                elif ok(cache[m2]):
                    lo = m2
                else:
                    lo, hi = m1, m2
            else:
                m = round(0.5 * (lo + hi), 1)
                probe([m])
                lo, hi = (m, hi) if ok(cache[m]) else (lo, m)
        out[crit] = {"pass": lo, "fail": hi, "estimate": round(0.5 * (lo + hi), 1)}
    print("LIMIT", json.dumps({"dir": a.dir, "body": body, "set": a.set, **out}))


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
    except Exception as exc:
        return {"error": f"{type(exc).__name__}: {exc}", "args": [str(a) for a in args]}


def cmd_oracle(a: argparse.Namespace) -> None:
    kps = [float(v) for v in (a.values[0] if a.values else "0,2,5,10").split(",")]
    kds = [float(v) for v in (a.values[1] if len(a.values) > 1 else "0,0.5,1").split(",")]
    dms = [float(v) for v in (a.values[2] if len(a.values) > 2 else "0.02,0.04,0.08").split(",")]
    mags = [float(v) for v in (a.values[3] if len(a.values) > 3 else "180").split(",")]
    jobs = [(a.config, a.set, a.dir, mg, kp, kd, dm, a.body, 6.5, a.joints) for mg in mags for kp in kps for kd in kds for dm in dms]
    if a.jobs > 1:
        with mp.get_context("fork").Pool(a.jobs, maxtasksperchild=4) as pool:
            res = pool.map(_oracle_worker, jobs, chunksize=1)
    else:
        res = [_oracle_worker(j) for j in jobs]
    for r in res:
        print(json.dumps(r), flush=True)


SEARCH_SPACE = {  # name: ("log", lo, hi) in log10, or ("choice", [...])
    "Q.com.position": ("log", 5.0, 8.0),
    "Q.com.orientation": ("log", 2.0, 7.0),
    "Q.com.velocity": ("log", 1.0, 5.0),
    "Q.com.angular_velocity": ("log", 1.0, 6.0),
    "Q.contact.position": ("log", 4.0, 8.0),
    "Q.contact.orientation": ("log", 3.0, 7.0),
    "Q.contact.velocity": ("log", 3.0, 6.0),
    "Q.contact.angular_velocity": ("log", 2.0, 6.0),
    "W.force": ("choice", [0.0, 0.3, 0.5, 0.8, 0.9]),
    "W.moment": ("choice", [0.0, 0.3, 0.5, 0.8, 0.9]),
    "contact_feedback": ("choice", ["control", "measured"]),
}


def _sample(rng: Any, space: dict[str, tuple], center: dict[str, Any] | None, spread: float) -> dict[str, Any]:
    out = {}
    for k, spec in space.items():
        if spec[0] == "log":
            if center is None:
                v = rng.uniform(spec[1], spec[2])
            else:
                v = min(spec[2], max(spec[1], math.log10(float(center[k])) + rng.normal(0.0, spread)))
            out[k] = float(f"{10.0 ** v:.2g}")
        else:
            if center is not None and rng.uniform() > spread:
                out[k] = center[k]
            else:
                out[k] = spec[1][rng.integers(len(spec[1]))]
    return out


def cmd_search(a: argparse.Namespace) -> None:
    """Random search (``--around`` a JSON point: Gaussian steps of ``--spread`` decades) over
    SEARCH_SPACE; every result appended to ``--out`` (JSONL)."""
    import numpy as np

    rng = np.random.default_rng(a.seed)
    space = dict(SEARCH_SPACE)
    if a.fix:
        for k in a.fix.split(","):
            space.pop(k, None)
    center = json.loads(a.around) if a.around else None
    points = [_sample(rng, space, center, a.spread) for _ in range(a.n)]
    jobs = [(a.config, a.set + [f"{_expand(k, a.state)}={v}" for k, v in pt.items()], a.duration, False) for pt in points]
    out = open(a.out, "a") if a.out else None
    for i in range(0, len(jobs), a.jobs):
        for pt, s in zip(points[i:i + a.jobs], run_many(jobs[i:i + a.jobs], a.jobs)):
            b = brief(s)
            b["score"] = round(score(s), 1)
            line = json.dumps({"point": pt, "base": a.set, **b})
            print(line, flush=True)
            if out:
                out.write(line + "\n")
                out.flush()


DESCENT_PARAMS = {  # name: ("log", factor) multiplicative steps, ("lin", step, lo, hi), ("choice", [...])
    "Q.com.position": ("log", 3.0),
    "Q.com.velocity": ("log", 3.0),
    "Q.com.orientation": ("log", 3.0),
    "Q.com.angular_velocity": ("log", 3.0),
    "Q.contact.position": ("log", 3.0),
    "Q.contact.orientation": ("log", 3.0),
    "Q.contact.velocity": ("log", 3.0),
    "Q.contact.angular_velocity": ("log", 3.0),
    "W.force": ("lin", 0.1, 0.0, 0.95),
    "W.moment": ("lin", 0.1, 0.0, 0.95),
    "P": ("log", 2.0),
    "contact_feedback": ("choice", ["control", "measured"]),
    "lqr": ("choice", ["continuous", "discrete"]),
}


def cmd_descent(a: argparse.Namespace) -> None:
    """Coordinate descent from ``--around`` (JSON, all DESCENT_PARAMS keys used): each parameter
    in turn is stepped up and down (both runs at once); a step is kept when the score drops.
    Stops after ``--n`` passes or when a pass changes nothing; a log factor halves (in log) then."""
    point = json.loads(a.around)
    names = [k for k in (a.param or DESCENT_PARAMS) if k in point]
    factors = {k: (a.step if a.step and DESCENT_PARAMS[k][0] == "log" else DESCENT_PARAMS[k][1]) for k in names if DESCENT_PARAMS[k][0] in ("log", "lin")}
    if a.step:
        factors.update({k: 0.05 for k in names if DESCENT_PARAMS[k][0] == "lin"})

    modes = a.modes.split(",")
    mode_weight = {"position": 1.0, "torque": a.torque_weight}

    def evaluate(pts: list[dict[str, Any]]) -> list[tuple[float, dict[str, Any]]]:
        """Score = sum over ``--modes`` (torque weighted by ``--torque-weight``); the brief is the first mode's."""
        jobs = [(a.config, a.set + [f"{_expand(k, a.state)}={v}" for k, v in pt.items()] + [f"simulation.control_mode={m}"], a.duration, False)
                for pt in pts for m in modes]
        res = run_many(jobs, a.jobs)
        out = []
        for i in range(len(pts)):
            group = res[i * len(modes):(i + 1) * len(modes)]
            total = sum(mode_weight[m] * score(s) if score(s) < 1e6 else 1e6 for m, s in zip(modes, group))
            s0 = dict(group[0])
            if len(modes) > 1:
                s0["_other"] = {m: brief(s) for m, s in zip(modes[1:], group[1:])}
            out.append((total, s0))
        return out

    best_score, best_s = evaluate([point])[0]
    print(json.dumps({"start": point, "score": round(best_score, 1), **brief(best_s), **({"other": best_s["_other"]} if "_other" in best_s else {})}), flush=True)
    for sweep in range(a.n):
        changed = False
        for k in names:
            kind = DESCENT_PARAMS[k][0]
            v = point[k]
            if kind == "log":
                f = factors[k]
                cands = [float(f"{v * f:.3g}"), float(f"{v / f:.3g}")]
            elif kind == "lin":
                st, lo, hi = factors[k], DESCENT_PARAMS[k][2], DESCENT_PARAMS[k][3]
                cands = sorted({round(min(hi, max(lo, v + st)), 3), round(min(hi, max(lo, v - st)), 3)} - {v})
            else:
                cands = [c for c in DESCENT_PARAMS[k][1] if c != v]
            if not cands:
                continue
            pts = [{**point, k: c} for c in cands]
            results = evaluate(pts)
            for c, (sc, s) in zip(cands, results):
                print(json.dumps({"try": {k: c}, "score": round(sc, 1), **brief(s), **({"other": s["_other"]} if "_other" in s else {})}), flush=True)
            j = min(range(len(results)), key=lambda i: results[i][0])
            if results[j][0] < best_score - a.tol_score:
                best_score, best_s = results[j]
                point = pts[j]
                changed = True
                print(json.dumps({"accept": {k: cands[j]}, "score": round(best_score, 1), "point": point}), flush=True)
        if not changed:
            if all(f <= (1.2 if DESCENT_PARAMS[k][0] == "log" else 0.03) for k, f in factors.items()):
                break
            factors = {k: (math.sqrt(f) if DESCENT_PARAMS[k][0] == "log" else f / 2) for k, f in factors.items()}
            print(json.dumps({"refine": factors}), flush=True)
    print("BEST", json.dumps({"point": point, "score": round(best_score, 1), **brief(best_s)}))


def cmd_robust(a: argparse.Namespace) -> None:
    """Robustness of a setting (``--around`` JSON point, may be {}): the nominal run, each log
    parameter of the point x/÷ ``--factor``, each W entry ±0.1, the controller's belief
    (model.Kfp/Kfd/Ktp/Ktd) x/÷ 1.5 and all pushes x 0.9 / 1.1. Prints each run and the worst."""
    point = json.loads(a.around) if a.around else {}
    f = a.factor
    variants: list[tuple[str, dict[str, Any], list[str]]] = [("nominal", point, [])]
    for k, v in point.items():
        kind = DESCENT_PARAMS.get(k, ("choice",))[0]
        if kind == "log":
            variants += [(f"{k} x{f:g}", {**point, k: float(f"{v * f:.3g}")}, []), (f"{k} /{f:g}", {**point, k: float(f"{v / f:.3g}")}, [])]
        elif kind == "lin":
            variants += [(f"{k} {d:+.1f}", {**point, k: round(min(0.95, max(0.0, v + d)), 3)}, []) for d in (0.1, -0.1)]
    from fsm_balance.config.loader import load_scenario

    sc = load_scenario(a.config, a.set)
    try:  # the balance state's belief as loaded (robot section merged)
        model = sc.tree["states"][a.state.split(".")[-1]]["model"]
    except (KeyError, TypeError):
        model = None
    if model is not None:
        for key in ("Kfp", "Kfd", "Ktp", "Ktd"):
            if key in model:
                for m in (1.5, 1 / 1.5):
                    variants.append((f"model.{key} x{m:.2f}", point, [f"{a.state}.model.{key}={float(model[key]) * m:.4g}"]))
    for m in (0.9, 1.1):
        pushes = ", ".join(f"{{at: {p.at}, body: {p.body}, force: [{p.force[0] * m:.1f}, {p.force[1] * m:.1f}, {p.force[2] * m:.1f}], duration: {p.duration}}}" for p in sc.config.perturbations)
        variants.append((f"pushes x{m}", point, [f"perturbations=[{pushes}]"]))
    jobs = [(a.config, a.set + [f"{_expand(k, a.state)}={v}" for k, v in pt.items()] + extra, a.duration, False) for _, pt, extra in variants]
    res = run_many(jobs, a.jobs)
    worst = None
    for (label, _, _), s in zip(variants, res):
        b = brief(s)
        sc_ = score(s)
        print(json.dumps({"variant": label, "score": round(sc_, 1), **b}), flush=True)
        if label != "nominal" and (worst is None or sc_ > worst[0]):
            worst = (sc_, label)
    print("WORST", json.dumps({"variant": worst[1] if worst else None, "score": round(worst[0], 1) if worst else None,
                               "falls": sum(1 for s in res if s.get("fell", True))}))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("cmd", choices=("eval", "sweep", "bisect", "bound", "oracle", "search", "descent", "robust"))
    p.add_argument("--config", default=str(DEFAULT_CONFIG))
    p.add_argument("--set", action="append", default=[], help="dotted.path=value (fsm-balance --set)")
    p.add_argument("--state", default="states.Compliant", help="prefix for relative --param paths")
    p.add_argument("--param", action="append", default=[])
    p.add_argument("--values", action="append", default=[])
    p.add_argument("--duration", type=float, default=None)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--trace", default=None, help="eval: save per-tick [t, dcom(3), (cop_x, cop_y, fz, fr) x L/R] to .npy")
    p.add_argument("--json", default=None, help="eval: write the full summary")
    p.add_argument("--dir", default="+x")
    p.add_argument("--criterion", default="both", choices=("survive", "clean", "both"))
    p.add_argument("--lo", type=float, default=50.0)
    p.add_argument("--hi", type=float, default=600.0)
    p.add_argument("--tol", type=float, default=5.0)
    p.add_argument("--body", default=None)
    p.add_argument("--n", type=int, default=20, help="search: samples")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--around", default=None, help="search: JSON point to sample around")
    p.add_argument("--spread", type=float, default=0.3, help="search: decades (log) / change probability (choice)")
    p.add_argument("--fix", default=None, help="search: comma-separated SEARCH_SPACE keys to leave out")
    p.add_argument("--tol-score", dest="tol_score", type=float, default=1.0, help="descent: minimum score gain to accept a step")
    p.add_argument("--out", default=None, help="search: JSONL results file (appended)")
    p.add_argument("--joints", default="ankle", help="oracle: ankle | ankle_hip | 'SUFFIX:gain,...' (joint-name suffix, offset gain)")
    p.add_argument("--factor", type=float, default=2.0, help="robust: multiplicative step of the log parameters")
    p.add_argument("--step", type=float, default=None, help="descent: initial log factor (lin steps 0.05 then)")
    p.add_argument("--modes", default="position", help="descent: control modes scored together, e.g. position,torque")
    p.add_argument("--torque-weight", dest="torque_weight", type=float, default=0.5, help="descent: weight of the torque-mode score")
    p.add_argument("--weights", default=None, help="score weights as JSON, e.g. '{\"fric\": 20}'")
    a = p.parse_args()
    if a.weights:
        WEIGHTS.update(json.loads(a.weights))
    if a.duration is None:
        a.duration = 7.0 if a.cmd == "bisect" else 12.0
    {"eval": cmd_eval, "sweep": cmd_sweep, "bisect": cmd_bisect, "bound": cmd_bound, "oracle": cmd_oracle, "search": cmd_search, "descent": cmd_descent, "robust": cmd_robust}[a.cmd](a)


if __name__ == "__main__":
    main()
