"""The plant's own contact stiffness, measured statically in MuJoCo: the oracle for the online
estimator (issue 13) where a contact is more than its pad.

The estimator fits what lies between a robot surface and the world: in the simulator the pad
*in series with* MuJoCo's soft surface-pad contact. With a stiff contact (the default time
constant, 2 physics steps) the series is the pad within a few per cent; a contact softened so
that a small palm sits flat (``contact_timeconst: 0.01``) is itself a spring, of stiffness
∝ (its four corner points' stiffness) × (their lever arm)², and on a 7 × 4.7 cm palm it is the
softer of the two in tilt.

The scenario runs ``--at`` seconds; its MuJoCo state is then saved and, for each contact with a
pad, axis (``normal``, ``tilt_x``, ``tilt_y`` of the surface's frame at that instant, R_0) and
load level, restored; an external wrench (a torque about the axis, or a force along the normal
at the surface origin) is applied to the surface's body with the servo targets frozen, and after
``--hold`` seconds of physics the last ``--average`` seconds give the surface's deflection
(R_0ᵀ (p_c − p_0), Θ(R_0ᵀ R_c), as :func:`~fsm_balance.compliance.estimator.contact_signals`)
and the *true* contact wrench (the MuJoCo contact forces, :meth:`Simulator.contact_wrench`).
The static stiffness is the least-squares slope of the wrench on the environment against the
deflection over the levels (SPEC §2 sign: k = −Δw / Δx). Nothing of the controller, the observer
or the estimator is used: it is the plant's truth, the number an exact estimator would return.

``--fit FROM TO`` adds the *dynamic* truth: over that window of the run, per tick, the same true
signals (the site's pose against its pose at FROM, its velocity, the MuJoCo contact wrench), the
samples gated as the estimator gates them (normal force ≥ ``--min-force``, CoP ≥ ``--cop-margin``
inside), and SPEC §2's per-axis model y = k x + d ẋ + c fitted by ordinary least squares. A
series of two spring-dampers (pad, soft contact) is not one spring-damper: where the two columns
differ, the motion's frequency content decides what any fit of that model returns.

    python benchmarks/contact_oracle.py configs/hand_on_table.yaml --at 16
    python benchmarks/contact_oracle.py configs/hand_on_table.yaml --at 22 --fit 17 22
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from fsm_balance.balance.estimation import SurfaceSample, whole
from fsm_balance.balance.estimation_config import EstimationConfig
from fsm_balance.compliance.estimator import ContactSignals, contact_signals
from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.control.loop import Ending, run_controller
from fsm_balance.sim.scene_info import PadInfo
from fsm_balance.sim.simulator import Simulator

# index in (x, y, z, tilt_x, tilt_y, yaw), and in the pad's joint gains (slide x, y, z, hinge x, y, z)
AXES = {"normal": 2, "tilt_x": 3, "tilt_y": 4}


@dataclass(frozen=True)
class Probe:
    """One static load case: the load [N or N.m], the surface's deflection and the wrench on it."""

    load: float
    deflection: np.ndarray  # (6,) [m, rad] in R_0
    wrench: np.ndarray  # (6,) [N, N.m] environment on robot, in R_0, about the surface origin


def surface_pose(sim: Simulator, surface: str) -> tuple[np.ndarray, np.ndarray]:
    """World <- surface (R [3x3], p [m]) from MuJoCo's site: the truth, not the observer's."""
    sid = sim.info.surface_sites[surface]
    return sim.data.site_xmat[sid].reshape(3, 3).copy(), sim.data.site_xpos[sid].copy()


def true_sample(sim: Simulator, surface: str, half_extents: tuple[float, float]) -> SurfaceSample:
    """The estimator's sample of ``surface`` from MuJoCo's truth: the site's pose and twist, the
    contact forces (world axes, about the surface origin)."""
    Rc, pc = surface_pose(sim, surface)
    twist = np.zeros(6)  # [angular, linear], world axes
    mujoco.mj_objectVelocity(sim.model, sim.data, mujoco.mjtObj.mjOBJ_SITE, sim.info.surface_sites[surface], twist, 0)
    w = sim.contact_wrench(surface)
    return SurfaceSample(Rc, pc, twist[3:], twist[:3], Rc @ w.force, Rc @ w.torque, half_extents)


def _signals(sample: SurfaceSample, R0: np.ndarray, p0: np.ndarray) -> ContactSignals:
    R = sample.rotation
    return contact_signals(R, sample.position, sample.linear_velocity, sample.angular_velocity,
                           R.T @ sample.force, R.T @ sample.moment, R0, p0)


def probe(sim: Simulator, state: np.ndarray, surface: str, half_extents: tuple[float, float], axis: str, load: float,
          hold: float, average: float) -> Probe:
    """Restore ``state``, load the surface's body along ``axis`` of R_0 by ``load``, settle, average."""
    m, d = sim.model, sim.data
    mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(m, d)
    R0, p0 = surface_pose(sim, surface)
    body = int(m.site_bodyid[sim.info.surface_sites[surface]])
    wrench = np.zeros(6)
    if axis == "normal":
        force = R0[:, 2] * load
        wrench[:3], wrench[3:] = force, np.cross(p0 - d.xipos[body], force)  # the force acts at the surface origin
    else:
        wrench[3:] = R0[:, AXES[axis] - 3] * load
    d.xfrc_applied[:] = 0.0
    d.xfrc_applied[body] = wrench
    n_hold, n_avg = round(hold / m.opt.timestep), max(1, round(average / m.opt.timestep))
    mujoco.mj_step(m, d, nstep=n_hold - n_avg)
    xs, ws = [], []
    for _ in range(n_avg):
        mujoco.mj_step(m, d)
        signals = _signals(true_sample(sim, surface, half_extents), R0, p0)
        xs.append(signals.deflection)
        ws.append(signals.wrench)
    d.xfrc_applied[:] = 0.0
    return Probe(load, np.mean(xs, axis=0), np.mean(ws, axis=0))


class TruthRecorder:
    """Per tick, between ``start`` and ``stop`` [s]: each registered contact's true signals (module docstring)."""

    def __init__(self, start: float, stop: float, gate: EstimationConfig) -> None:
        self.start, self.stop, self.gate = start, stop, gate
        self.reference: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.rows: dict[str, list[ContactSignals]] = {}

    def __call__(self, ctl: Controller) -> None:
        if not self.start <= ctl.time <= self.stop:
            return
        for contact in ctl.contacts.values():
            s = contact.robot_surface
            sample = true_sample(ctl.sim, s, tuple(ctl.module.surfaces[s].half_extents))
            R0, p0 = self.reference.setdefault(s, (sample.rotation, sample.position))
            if whole(sample, self.gate)[0]:  # the estimator's own gate
                self.rows.setdefault(s, []).append(_signals(sample, R0, p0))

    def fit(self, surface: str, index: int) -> float | None:
        """k of y = k x + d ẋ + c on the axis (None: fewer than 50 valid samples)."""
        rows = self.rows[surface]
        if len(rows) < 50:
            return None
        x = np.array([r.deflection[index] for r in rows])
        xd = np.array([r.rate[index] for r in rows])
        y = -np.array([r.wrench[index] for r in rows])
        A = np.column_stack([x, xd, np.ones_like(x)])
        return float(np.linalg.lstsq(A, y, rcond=None)[0][0])


def static_stiffness(probes: list[Probe], index: int) -> float:
    """k = −dw/dx (SPEC §2: the wrench on the environment is −w) by least squares over the probes."""
    x = np.array([p.deflection[index] for p in probes])
    y = -np.array([p.wrench[index] for p in probes])
    A = np.column_stack([x, np.ones_like(x)])
    return float(np.linalg.lstsq(A, y, rcond=None)[0][0])


def loads(sim: Simulator, surface: str, half_extents: tuple[float, float], axis: str, fraction: float,
          levels: int) -> np.ndarray:
    """Symmetric load levels: ``fraction`` of the surface's normal force [N], times its smaller
    half-width [m] for a tilt (the CoP then moves ``fraction`` of the way to the nearer edge)."""
    fz = abs(float(sim.contact_wrench(surface).force[2]))
    top = fraction * fz * (1.0 if axis == "normal" else min(half_extents))
    return np.linspace(-top, top, levels)


def measure(ctl: Controller, fraction: float, levels: int, hold: float, average: float,
            surfaces: tuple[str, ...] | None = None) -> dict[str, dict[str, dict[str, float]]]:
    """{surface: {axis: {oracle, pad}}} for every contact of the run that stands on a pad (or those of ``surfaces``)."""
    sim = ctl.sim
    m, d = sim.model, sim.data
    state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    out: dict[str, dict[str, dict[str, float]]] = {}
    for contact in ctl.contacts.values():
        s = contact.robot_surface
        pad = _pad_under(ctl, s)
        if pad is None or (surfaces is not None and s not in surfaces):
            continue
        out[s] = {}
        for axis, index in AXES.items():
            half = tuple(ctl.module.surfaces[s].half_extents)
            probes = [probe(sim, state, s, half, axis, float(f), hold, average)
                      for f in loads(sim, s, half, axis, fraction, levels)]
            out[s][axis] = {"oracle": static_stiffness(probes, index), "pad": float(pad.stiffness[index])}
    mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(m, d)
    return out


def _pad_under(ctl: Controller, surface: str) -> PadInfo | None:
    """The pad the surface rests on: the one whose geom its contact touches now."""
    sim = ctl.sim
    geom = sim.info.surface_geoms[surface]
    d = sim.data
    touching = {int(c.geom1) for c in d.contact[: d.ncon] if int(c.geom2) == geom}
    touching |= {int(c.geom2) for c in d.contact[: d.ncon] if int(c.geom1) == geom}
    for pad in sim.info.pads.values():
        if pad.geom_id in touching:
            return pad
    return None


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("config", type=Path)
    p.add_argument("--at", type=float, default=16.0, help="[s] run this long, then measure (the robot at rest)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scenario overrides")
    p.add_argument("--fraction", type=float, default=0.1, help="largest load: this x the normal force (x the half-width for a tilt)")
    p.add_argument("--levels", type=int, default=5)
    p.add_argument("--hold", type=float, default=1.5, help="[s] physics per load level")
    p.add_argument("--average", type=float, default=0.25, help="[s] the last part of it averaged")
    p.add_argument("--fit", type=float, nargs=2, default=None, metavar=("FROM", "TO"),
                   help="[s] also fit the dynamic truth over this window of the run (module docstring)")
    p.add_argument("--min-force", type=float, default=20.0, help="[N] --fit: a loaded contact (the estimator's default)")
    p.add_argument("--cop-margin", type=float, default=0.01, help="[m] --fit: CoP inside (the estimator's default)")
    p.add_argument("--json", type=Path, default=None)
    a = p.parse_args()
    ctl = Controller(load_scenario(a.config, a.set))
    gate = EstimationConfig(min_force=a.min_force, cop_margin=a.cop_margin)
    recorder = TruthRecorder(*a.fit, gate) if a.fit is not None else None
    run_controller(ctl, Ending(a.at), recorder)
    estimates = ctl.balance.estimation.estimates() if ctl.balance is not None and ctl.balance.estimation is not None else {}
    result = measure(ctl, a.fraction, a.levels, a.hold, a.average)
    print(f"{a.config.name} at {a.at:g} s: static stiffness of the plant (pad + MuJoCo contact) against the pad alone")
    print(f"{'surface':12s} {'axis':7s} {'pad':>9s} {'oracle':>9s} {'oracle/pad':>10s} {'estimate':>9s} {'est/oracle':>10s}"
          f" {'dynamic':>9s} {'dyn/oracle':>10s}")
    for s, axes in result.items():
        for axis, r in axes.items():
            est = _estimate(estimates.get(s), axis)
            dyn = recorder.fit(s, AXES[axis]) if recorder is not None and s in recorder.rows else None
            r["estimate"], r["dynamic"] = est, dyn
            print(f"{s:12s} {axis:7s} {r['pad']:9.0f} {r['oracle']:9.0f} {r['oracle'] / r['pad'] - 1:+10.1%}"
                  f" {_versus(est, r['oracle'])} {_versus(dyn, r['oracle'])}")
    if a.json is not None:
        a.json.write_text(json.dumps(result, indent=1))


def _versus(value: float | None, oracle: float) -> str:
    return f"{value:9.0f} {value / oracle - 1:+10.1%}" if value is not None else f"{'-':>9s} {'-':>10s}"


def _estimate(est: dict[str, list[float]] | None, axis: str) -> float | None:
    if est is None:
        return None
    return float(est["Kfp"][2]) if axis == "normal" else float(est["Ktp"][AXES[axis] - 3])


if __name__ == "__main__":
    main()
