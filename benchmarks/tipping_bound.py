"""The rigid-body tipping bound of a short push at the trunk: no controller acting through the feet
(without stepping) survives a push whose impulse tips the whole robot over a support edge.

The robot stands ``--at`` seconds (no pushes); then, for each horizontal direction, the support
edge it would tip over is the line of the feet farthest that way, and the whole robot is taken as
one rigid body pivoting about it. A horizontal impulse J at the push point, at height h_p above
the edge, gives it the angular momentum L = J h_p about the edge; it tips over when the kinetic
energy L² / (2 I_edge) reaches the work to lift the CoM over the edge, M g (r − z_c):

    J_tip = √(2 I_edge M g (r − z_c)) / h_p,   I_edge = I_c + M r²,   r = √(d² + z_c²)

(d: the CoM's horizontal distance to the edge, z_c its height above it, I_c the composite inertia
about the CoM around the edge's axis). The push force of a push lasting ``--duration`` is J / T.
The support points are the contacts' origins: exact for point feet (a quadruped); for soles the
edge would be their outer corners, which this script does not take (it refuses planar contacts).
It neglects what the pads' and joints' damping dissipates and what the legs' own motion absorbs
(both let a robot survive a little more) and a foot that slips or lifts early (which makes it fall
sooner): a measured limit near it leaves little for a better balance law to win without stepping.

    python benchmarks/tipping_bound.py configs/quadruped_standing.yaml --body base
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fsm_balance.balance.driving import CompositeInertia
from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.control.loop import Ending, run_controller
from fsm_balance.mechanics import GRAVITY_ACCELERATION


def composite(ctl: Controller) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], CoM [m] and composite inertia about the CoM [kg.m²] (world axes) of the observed robot
    (``ctl.real``, the balance's own :class:`~fsm_balance.balance.driving.CompositeInertia`)."""
    real = ctl.real
    return real.mass, np.array(real.com(), dtype=float), CompositeInertia(real.model)(real.q, real.v)


def tipping_impulse(mass: float, com: np.ndarray, inertia: np.ndarray, feet: np.ndarray, push_point: np.ndarray,
                    direction: np.ndarray) -> float:
    """J_tip [N.s] (module docstring) for a horizontal unit ``direction`` (world): the edge is the
    line through the feet [m] farthest along it, perpendicular to it."""
    along = feet @ direction
    edge = feet[np.argmax(along)]  # a point of the edge (the feet there share its projection for a symmetric stance)
    d = float(along.max() - com @ direction)
    z_c = float(com[2] - edge[2])
    h_p = float(push_point[2] - edge[2])
    r = float(np.hypot(d, z_c))
    axis = np.cross([0.0, 0.0, 1.0], direction)  # the edge's axis
    i_edge = float(axis @ inertia @ axis) + mass * r * r
    return float(np.sqrt(2.0 * i_edge * mass * GRAVITY_ACCELERATION * (r - z_c)) / h_p)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("config")
    p.add_argument("--body", required=True, help="the pushed body (its CoM is the push point)")
    p.add_argument("--at", type=float, default=2.9, help="simulated seconds standing before the geometry is read [s]")
    p.add_argument("--duration", type=float, default=0.1, help="push duration [s]")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = p.parse_args()
    ctl = Controller(load_scenario(Path(args.config), ["perturbations=[]", *args.set]))
    run_controller(ctl, Ending(args.at), lambda _c: None)
    mass, com, inertia = composite(ctl)
    sites = ctl.sim.info.surface_sites
    planar = [c.robot_surface for c in ctl.contacts.values() if not ctl.module.surfaces[c.robot_surface].point]
    if planar:
        raise SystemExit(f"planar contacts {planar}: the bound takes point contacts only (module docstring)")
    feet = np.array([ctl.sim.data.site_xpos[sites[c.robot_surface]] for c in ctl.contacts.values()])
    push_point = ctl.sim.data.xipos[ctl.sim.model.body(args.body).id]
    print(f"mass {mass:.2f} kg, CoM {np.round(com, 4)} m, push point {np.round(push_point, 4)} m, {len(feet)} contacts")
    for name, direction in (("+x", (1.0, 0.0, 0.0)), ("-x", (-1.0, 0.0, 0.0)), ("+y", (0.0, 1.0, 0.0)), ("-y", (0.0, -1.0, 0.0))):
        j = tipping_impulse(mass, com, inertia, feet, push_point, np.array(direction))
        print(f"{name}: tipping impulse {j:.1f} N.s = {j / args.duration:.0f} N for {args.duration} s")


if __name__ == "__main__":
    main()
