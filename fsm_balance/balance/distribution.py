"""mc_rtc's force-distribution QP (``distributeWrench``) over the feet of a LIPM stabilizer.

Variables: each foot's wrench (force, torque) in its surface frame about the sole centre. Cost:
w_net ‖Σ wrench − desired‖² (about the desired ZMP), w_ankle ‖ankle torques‖² (anisotropic,
:data:`ANKLE_WEIGHTS`) and, with two feet, w_pressure ‖pressure ratio‖² (the vertical load
split follows the ZMP's position between the ankles). Constraints: each sole's contact wrench
cone (:func:`fsm_balance.mechanics.wrench_cone` with the yaw rows, f_z ≥ ``min_pressure``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from qpsolvers import solve_qp

from fsm_balance.balance.stabilizer_config import FDQPWeights
from fsm_balance.mechanics import Wrench, wrench_cone

ANKLE_WEIGHTS = np.array([1e-3, 1e-3, 1e-4, 1.0, 1.0, 1e-4])  # (fx, fy, fz, τx, τy, τz) of mc_rtc's FDQP


@dataclass
class FootContact:
    """One foot of the distribution: its contact frame and sole (world)."""

    name: str
    rotation: np.ndarray  # world <- surface
    position: np.ndarray  # [m] sole centre
    ankle: np.ndarray  # [m] ankle point (the surface's body origin)
    half_extents: tuple[float, float]  # [m] (x, y)


@dataclass
class Distribution:
    wrenches: dict[str, tuple[np.ndarray, np.ndarray]]  # surface -> (force, torque), surface frame
    net_force: np.ndarray  # [N] world
    net_moment: np.ndarray  # [N.m] world, about the world origin
    success: bool


def distribute_wrench(feet: list[FootContact], force: np.ndarray, moment: np.ndarray, zmp: np.ndarray, *,
                      friction: float, min_pressure: float, weights: FDQPWeights) -> Distribution:
    """The distribution QP (see the module docstring); ``moment`` [N.m] about the world origin,
    ``zmp`` [m] the desired ZMP. Without a solution: the weight shared, CoPs centred."""
    n = len(feet)
    nv = 6 * n
    rows_A: list[np.ndarray] = []
    rows_b: list[np.ndarray] = []
    net = np.zeros((6, nv))
    for i, foot in enumerate(feet):
        R = foot.rotation
        net[:3, 6 * i:6 * i + 3] = R
        net[3:, 6 * i:6 * i + 3] = pin.skew(foot.position - zmp) @ R
        net[3:, 6 * i + 3:6 * i + 6] = R
    w_net = math.sqrt(weights.net_wrench)
    rows_A.append(w_net * net)
    rows_b.append(w_net * np.concatenate([force, moment - np.cross(zmp, force)]))
    w_ankle = math.sqrt(weights.ankle_torque)
    for i, foot in enumerate(feet):
        r_local = foot.rotation.T @ (foot.position - foot.ankle)
        about_ankle = np.zeros((6, nv))
        about_ankle[:3, 6 * i:6 * i + 3] = np.eye(3)
        about_ankle[3:, 6 * i:6 * i + 3] = pin.skew(r_local)
        about_ankle[3:, 6 * i + 3:6 * i + 6] = np.eye(3)
        rows_A.append(w_ankle * ANKLE_WEIGHTS[:, None] * about_ankle)
        rows_b.append(np.zeros(6))
    if n == 2:
        a, b = feet[0].ankle[:2], feet[1].ankle[:2]
        d = b - a
        ratio_b = float(np.clip(np.dot(zmp[:2] - a, d) / max(np.dot(d, d), 1e-12), 0.0, 1.0))
        row = np.zeros((1, nv))
        row[0, 2] = ratio_b  # ratio_b f_a,z = (1 − ratio_b) f_b,z
        row[0, 8] = -(1.0 - ratio_b)
        rows_A.append(math.sqrt(weights.pressure) * row)
        rows_b.append(np.zeros(1))
    A = np.vstack(rows_A)
    b = np.concatenate(rows_b)
    P = A.T @ A + 1e-9 * np.eye(nv)
    q = -A.T @ b
    G = np.zeros((0, nv))
    h = np.zeros(0)
    for i, foot in enumerate(feet):
        Gi, hi = wrench_cone(friction=friction, half_extents=foot.half_extents, min_force=min_pressure, yaw=True)
        block = np.zeros((Gi.shape[0], nv))
        block[:, 6 * i:6 * i + 6] = Gi
        G, h = np.vstack([G, block]), np.concatenate([h, hi])
    x = solve_qp(P, q, G, h, solver="daqp")
    success = x is not None
    if x is None:
        x = np.zeros(nv)
        for i in range(n):
            x[6 * i + 2] = max(float(force[2]) / n, min_pressure)
    wrenches = {}
    total = Wrench.zero()
    for i, foot in enumerate(feet):
        w = Wrench(x[6 * i:6 * i + 3].copy(), x[6 * i + 3:6 * i + 6].copy())
        wrenches[foot.name] = (w.force, w.torque)
        total = total + w.to_world(foot.rotation, foot.position)
    return Distribution(wrenches, total.force, total.torque, success)
