"""F/T sensor compensation: the environment's wrench at every sensed surface in one vectorised pass.

A MuJoCo force/torque sensor reads the parent's wrench on the sensor body, in the site (= surface)
frame, about the site. The environment's wrench on the robot at that surface is what remains of
the subtree's rate of momentum once the parent's wrench and the applied perturbations are taken
out (Newton–Euler on the bodies below the sensor)::

    F_k = m_k a_k − f_app,k                                   a_k: CoM acceleration minus g
    T_k = (x_k − o) × F_k + I_k α_k + ω_k × I_k ω_k − τ_app,k  about the site origin o
    f_env = Σ_k F_k − f_parent,   τ_env = Σ_k T_k − τ_parent

with ``a_k = a_lin + α × r + ω × (v_lin + ω × r)`` from MuJoCo's ``cvel``/``cacc`` (spatial
velocity and acceleration at the tree's c-frame point, ``r`` the body CoM from it; ``cacc``
carries the −g offset). Every sensor's bodies are stacked, so one call costs the same numpy
operations whatever the number of sensors.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from fsm_balance.sim.scene_info import ForceSensorInfo

_P1 = np.array([1, 2, 0])  # cross product component permutations: (a × b)_i = a_P1 b_P2 − a_P2 b_P1
_P2 = np.array([2, 0, 1])


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of broadcastable (..., 3) arrays (one call for every row; np.cross
    costs ~30 us per call on small arrays)."""
    return a[..., _P1] * b[..., _P2] - a[..., _P2] * b[..., _P1]


class Wrench(NamedTuple):
    """A wrench the environment exerts on the robot, in a surface frame, about its origin; unpacks as ``f, t``."""

    force: np.ndarray  # (3,) [N]
    torque: np.ndarray  # (3,) [N.m]

    def vector(self) -> np.ndarray:
        """(6,) ``[force, torque]``."""
        return np.concatenate([self.force, self.torque])


class SensorCompensation:
    """Index arrays of every F/T sensor, their subtrees and inertias (see the module docstring)."""

    def __init__(self, model: mujoco.MjModel, sensors: list[ForceSensorInfo]) -> None:
        self.surfaces = [fs.surface for fs in sensors]
        self._sites = np.array([fs.site_id for fs in sensors], int)
        self._reading = np.array(
            [[*range(fs.force_adr, fs.force_adr + 3), *range(fs.torque_adr, fs.torque_adr + 3)] for fs in sensors], int
        ).reshape(-1, 6)  # sensordata addresses: force then torque
        self._bodies = np.concatenate([fs.subtree for fs in sensors]) if sensors else np.zeros(0, int)
        self._group = np.concatenate([np.full(len(fs.subtree), i) for i, fs in enumerate(sensors)]) if sensors else np.zeros(0, int)
        self._sum = (self._group[None, :] == np.arange(len(sensors))[:, None]).astype(float)  # (sensors, bodies)
        self._mass = model.body_mass[self._bodies][:, None]  # [kg]
        self._inertia = model.body_inertia[self._bodies]  # [kg.m^2] principal, body inertial frame
        self._root = model.body_rootid[self._bodies]

    def wrenches(self, d: mujoco.MjData) -> dict[str, Wrench]:
        """Env-on-robot wrench at each sensor's surface, surface frame, about its origin."""
        if not self.surfaces:
            return {}
        o = d.site_xpos[self._sites]
        Rs = d.site_xmat[self._sites].reshape(-1, 3, 3)
        reading = d.sensordata[self._reading]
        f_parent = np.einsum("sij,sj->si", Rs, reading[:, :3])  # world axes, about the site
        t_parent = np.einsum("sij,sj->si", Rs, reading[:, 3:])
        b = self._bodies
        x = d.xipos[b]  # body CoMs [m]
        cvel, cacc = d.cvel[b], d.cacc[b]
        w, vlin, alpha, alin = cvel[:, :3], cvel[:, 3:], cacc[:, :3], cacc[:, 3:]
        r = x - d.subtree_com[self._root]
        Rb = d.ximat[b].reshape(-1, 3, 3)
        Iw = np.einsum("kij,kj->ki", Rb, self._inertia * np.einsum("kji,kj->ki", Rb, w))  # I ω, world axes
        Ia = np.einsum("kij,kj->ki", Rb, self._inertia * np.einsum("kji,kj->ki", Rb, alpha))  # I α
        arm = cross_rows(np.stack((w, alpha)), r)  # ω × r, α × r
        v_com = vlin + arm[0]
        gyro = cross_rows(w, np.stack((v_com, Iw)))  # ω × v_com, ω × I ω
        a_com = alin + arm[1] + gyro[0]  # classical CoM acceleration minus g
        applied = d.xfrc_applied[b]
        F = self._mass * a_com - applied[:, :3]
        T = cross_rows(x - o[self._group], F) + Ia + gyro[1] - applied[:, 3:]
        f_env = self._sum @ F - f_parent
        t_env = self._sum @ T - t_parent
        f_loc = np.einsum("sji,sj->si", Rs, f_env)  # surface frame
        t_loc = np.einsum("sji,sj->si", Rs, t_env)
        return {s: Wrench(f_loc[i], t_loc[i]) for i, s in enumerate(self.surfaces)}
