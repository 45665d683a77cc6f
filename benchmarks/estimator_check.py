"""The contact compliance estimator on simulator data: configs/compliant_standing.yaml, offline.

Runs the scenario in-process (the loop of ``fsm-balance run``) for the first seconds of
standing plus the first push, records per foot what the controller sees each tick (the
observed surface pose and twist from ``ctl.real``, the F/T wrench from ``ctl.observation``),
and the simulator's pad state (its deflection and spring wrench, the truth), then feeds
:class:`~fsm_balance.compliance.estimator.ContactEstimator` three ways:

- ``kinematics``: deflection against the surface pose at the first tick, wrench from the
  F/T sensor: what a real robot has (the rest pose is unknown; the bias absorbs it);
- ``rest``: deflection against the pad's rest frame (simulator only), F/T wrench;
- ``pad``: the pad's own joint deflection and spring wrench (the estimator alone, no contact
  and no kinematics in between).

A sample is valid (the contact model holds) when the sole carries load with its CoP at least
``--cop-margin`` inside the sole: with the CoP at the edge the sole rolls on it and the pad no
longer follows the sole. The pads' truth is each pad's own gains (every pad of the floor gets
the full ``environment.floor`` values: linear_stiffness 2e4 N/m per pad, not split).

    python benchmarks/estimator_check.py [--duration 4.5] [--force-noise 2] [--cop-margin 0.01]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from fsm_balance.compliance.estimator import AXES, ContactEstimate, ContactEstimator, ContactSignals, contact_signals
from fsm_balance.compliance.estimator_config import EstimatorConfig
from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.control.observer import GroundTruthObserver
from fsm_balance.mechanics import Wrench, cop_margin

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "compliant_standing.yaml"
ROW_KEYS = ("R", "p", "v", "w", "f", "t", "pad_x", "pad_v", "pad_w")  # surface pose, twist, F/T wrench; pad deflection, rate, wrench


@dataclass
class Trace:
    """One foot's signals, one row per tick."""

    surface: str
    rest_rotation: np.ndarray  # (3, 3) world <- pad rest frame
    rest_position: np.ndarray  # (3,) [m]
    truth_k: np.ndarray  # (6,) pad stiffness per axis [N/m x3, N.m/rad x3]
    truth_d: np.ndarray  # (6,) pad damping per axis
    half_extents: tuple[float, float]  # [m] sole
    rows: dict[str, list[np.ndarray]] = field(default_factory=lambda: {k: [] for k in ROW_KEYS})

    def array(self, key: str) -> np.ndarray:
        return np.array(self.rows[key])


def record(duration: float, force_noise: float) -> tuple[np.ndarray, dict[str, Trace], Controller]:
    """Tick the scenario for ``duration`` [s]; the observation of each tick and the pads at that instant."""
    ctl = Controller(load_scenario(CONFIG, []), observer=GroundTruthObserver(force_noise=force_noise))
    pad_of = {p.under: name for name, p in ctl.sim.info.pads.items() if p.under is not None}  # surface -> its floor pad
    traces = {}
    for c in ctl.contacts.values():
        s, pad = c.robot_surface, ctl.sim.info.pads[pad_of[c.robot_surface]]
        traces[s] = Trace(s, pad.rest_rotation, pad.rest_position, pad.stiffness, pad.damping, ctl.module.surfaces[s].half_extents)
    times = []
    while ctl.time < duration - 1e-9 and not ctl.sim_fell:
        pad_states = ctl.sim.pad_states()  # the physics state the tick observes
        times.append(ctl.time)
        ctl.tick()
        for s, tr in traces.items():
            R, p = ctl.real.frame_pose(s)
            v, w = ctl.real.frame_velocity(s)
            f, t = ctl.observation.wrenches[s]
            ps = pad_states[pad_of[s]]
            for key, val in (("R", R), ("p", p), ("v", v), ("w", w), ("f", f), ("t", t),
                             ("pad_x", np.r_[ps.displacement, ps.rotation]), ("pad_v", ps.velocity), ("pad_w", ps.wrench)):
                tr.rows[key].append(np.asarray(val, float))
    return np.array(times), traces, ctl


def valid_samples(tr: Trace, margin: float, min_force: float) -> np.ndarray:
    """(n,) bool: the sole is loaded and its CoP at least ``margin`` [m] inside."""
    f, t = tr.array("f"), tr.array("t")
    return np.array([fi[2] > min_force and cop_margin(Wrench(fi, ti).cop(), tr.half_extents) >= margin for fi, ti in zip(f, t)])


def signals(tr: Trace, reference: str) -> list[ContactSignals]:
    """The estimator's samples of one foot for a reference: "kinematics", "rest" or "pad"."""
    if reference == "pad":  # the pad's joints: deflection from rest, its spring's wrench (what the pad passes on to the sole)
        return [ContactSignals(x, v, w) for x, v, w in zip(tr.array("pad_x"), tr.array("pad_v"), tr.array("pad_w"))]
    R, p = tr.array("R"), tr.array("p")
    R0, p0 = (R[0], p[0]) if reference == "kinematics" else (tr.rest_rotation, tr.rest_position)
    return [contact_signals(Ri, pi, vi, wi, fi, ti, R0, p0)
            for Ri, pi, vi, wi, fi, ti in zip(R, p, tr.array("v"), tr.array("w"), tr.array("f"), tr.array("t"))]


def estimate(samples: list[ContactSignals], valid: np.ndarray, belief: dict[str, float],
             stops: list[int]) -> list[tuple[ContactEstimate, np.ndarray]]:
    """The estimator fed with the valid samples, started from the controller's belief (the YAML's
    model): its estimate and excited-update counts (6, 2) after each of the ``stops`` samples."""
    est = ContactEstimator(EstimatorConfig(), belief["Kfp"], belief["Kfd"], belief["Ktp"], belief["Ktd"])
    out = []
    for i, (s, ok) in enumerate(zip(samples, valid)):
        est.update(s, valid=bool(ok))
        if i + 1 in stops:
            out.append((est.estimate(), est.axes.updates.copy()))
    return out


def report(name: str, e: ContactEstimate, updates: np.ndarray, tr: Trace) -> None:
    print(f"  {name}:")
    k, d = np.r_[e.Kfp, e.Ktp], np.r_[e.Kfd, e.Ktd]
    ks, ds = np.r_[e.Kfp_std, e.Ktp_std], np.r_[e.Kfd_std, e.Ktd_std]
    for label, vals, stds, truth, ready, n in (("K", k, ks, tr.truth_k, e.stiffness_ready, updates[:, 0]),
                                               ("D", d, ds, tr.truth_d, e.damping_ready, updates[:, 1])):
        cells = []
        for i in range(6):
            mark = f"{100 * (vals[i] / truth[i] - 1):+6.1f}%" if ready[i] else "  prior"
            cells.append(f"{vals[i]:9.4g}±{stds[i]:<8.2g}{mark} n={n[i]:<4}")
        print(f"    {label} " + " | ".join(cells))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=4.5, help="[s] simulated: 3 s standing, the first push at 3 s")
    ap.add_argument("--force-noise", type=float, default=0.0, help="[N] std of the F/T force noise")
    ap.add_argument("--cop-margin", type=float, default=0.01, help="[m] a sample is valid with the CoP this far inside the sole")
    ap.add_argument("--min-force", type=float, default=20.0, help="[N] a sample is valid with this normal force")
    args = ap.parse_args()
    times, traces, ctl = record(args.duration, args.force_noise)
    belief = {k: float(v) for k, v in yaml.safe_load(CONFIG.read_text())["states"]["Compliant"]["model"].items()}
    print(f"compliant_standing, {times[-1] + ctl.dt:.2f} s{' (fell)' if ctl.sim_fell else ''}, force noise {args.force_noise} N, "
          f"belief {belief}\naxes {', '.join(AXES)}; value±std, error to the pad's truth, n = excited updates")
    push_at = min((p.at for p in ctl.config.perturbations), default=times[-1])
    stops = [int(np.searchsorted(times, push_at - 1e-9)), len(times)]
    for s, tr in traces.items():
        valid = valid_samples(tr, args.cop_margin, args.min_force)
        print(f"{s}: truth K {tr.truth_k.tolist()}, D {tr.truth_d.tolist()}; {valid.sum()} valid samples of {valid.size}")
        for ref in ("kinematics", "rest", "pad"):
            for stop, (e, updates) in zip(stops, estimate(signals(tr, ref), valid, belief, stops)):
                report(f"{ref}, t = {times[stop - 1] + ctl.dt:.2f} s", e, updates, tr)


if __name__ == "__main__":
    main()
