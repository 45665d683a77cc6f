"""The balanced contacts' reference wrenches along the moving reference (thesis, Future Work: a
trajectory reference instead of a stationary one), with the known external wrenches.

A capture fixes the reference wrenches f*_i, τ*_i (on the robot, world axes, about each contact's
origin) of a stationary equilibrium. When the CoM reference accelerates (c̈*(t) from
:class:`~fsm_balance.balance.component_reference.MovingReference`) or a contact that is not
balanced yet pushes on the robot (an AddContact approach: mc_rtc's stabilizer "external
wrenches"), the wrenches the contacts must carry change; with the force-weighted trade-off
(W → 1) the law would otherwise fight the motion it is asked to follow. Between re-linearisations
the reference wrenches follow, least norm, the equilibrium of the reduced model's Newton–Euler
equations about the CoM (eq. 2.11–2.12 with the reference's acceleration, angular momentum rate 0):

    Σ f_i = m (c̈* − g) − Σ_e f_e,     Σ (l_i × f_i + τ_i) = −Σ_e (l_e × f_e + τ_e)

    A w = b(t),   w*(t) = w*_capture + A⁺ (b(t) − b_capture),   A⁺ = Aᵀ (A Aᵀ)⁻¹

(l: CoM → contact origin [m], world; e: the sensed surfaces outside the balanced set). The law is
unchanged: the owner evaluates it on the observation whose measured wrenches are shifted by
−A⁺ (b(t) − b_capture), which is z^Δ = Rᵀ K⁻¹ (f*(t) − f) of eq. 2.26 (SPEC §5).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from fsm_balance.balance.observation import BalanceObservation
from fsm_balance.mechanics import GRAVITY

ExternalWrench = tuple[np.ndarray, np.ndarray, np.ndarray]  # (lever CoM -> origin [m], force [N], moment [N.m]), world


def touch_wrench(force: np.ndarray, moment: np.ndarray, normal: np.ndarray, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """What of a touching surface's tared measured wrench (force [N], moment [N.m] about its origin,
    world) is fed forward as an external wrench: ``"wrench"`` all of it; ``"normal"`` the force along
    the surface's unit ``normal`` (world) and no moment, the environment's push-back. A touch's
    tangential force and moment are mostly the robot's own bracing against the surface; fed forward,
    the balanced contacts take the opposite, which braces harder (a loop on an internal force)."""
    if mode == "wrench":
        return np.asarray(force, float), np.asarray(moment, float)
    if mode == "normal":
        n = np.asarray(normal, float)
        return float(n @ force) * n, np.zeros(3)
    raise ValueError(f"external wrench mode {mode!r}; valid options: 'normal', 'wrench'")


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def equilibrium_matrix(levers: np.ndarray) -> np.ndarray:
    """A (6, 6 n): the net force and the net moment about the CoM of n contact wrenches
    (w = (f_1, τ_1, …, f_n, τ_n)); ``levers`` (n, 3) [m] CoM -> contact origin, world."""
    n = len(levers)
    A = np.zeros((6, 6 * n))
    for i, lever in enumerate(levers):
        A[0:3, 6 * i:6 * i + 3] = np.eye(3)
        A[3:6, 6 * i:6 * i + 3] = _skew(np.asarray(lever, float))
        A[3:6, 6 * i + 3:6 * i + 6] = np.eye(3)
    return A


def equilibrium_rhs(mass: float, acceleration: np.ndarray, external: Sequence[ExternalWrench] = ()) -> np.ndarray:
    """b (6,): what the balanced contacts must give, net force [N] and moment about the CoM [N.m]."""
    b = np.concatenate([mass * (np.asarray(acceleration, float) - GRAVITY), np.zeros(3)])
    for lever, force, moment in external:
        b[0:3] -= force
        b[3:6] -= np.cross(lever, force) + moment
    return b


def least_norm_change(levers: np.ndarray, residual: np.ndarray, points: Sequence[bool] = ()) -> np.ndarray:
    """(n, 6) A⁺ r: the least-norm change of n contact wrenches (force, moment) that changes their
    net force and moment about the CoM by ``residual`` r (6,). ``points[i]`` True: contact i is a
    point (a quadruped's foot), which exerts no moment: its moment columns of A are dropped, so its
    change is a force only (A keeps full row rank with three non-collinear points)."""
    A = equilibrium_matrix(levers)
    for i, point in enumerate(points):
        if point:
            A[:, 6 * i + 3:6 * i + 6] = 0.0
    return (A.T @ np.linalg.solve(A @ A.T, np.asarray(residual, float))).reshape(len(levers), 6)


def wrench_shift(levers: np.ndarray, b: np.ndarray, b_capture: np.ndarray, points: Sequence[bool] = ()) -> np.ndarray:
    """(n, 6) A⁺ (b − b_capture): the least-norm change of the reference wrenches (force, moment;
    ``points``: see :func:`least_norm_change`)."""
    return least_norm_change(levers, np.asarray(b, float) - np.asarray(b_capture, float), points)


def shifted_observation(obs: BalanceObservation, shift: np.ndarray) -> BalanceObservation:
    """``obs`` with each contact's measured wrench less its reference's shift (``shift`` (n, 6),
    the contacts in ``obs`` order): the law then sees f*(t) − f as its force error."""
    contacts = tuple(dataclasses.replace(c, force=c.force - s[:3], moment=c.moment - s[3:])
                     for c, s in zip(obs.contacts, shift))
    return dataclasses.replace(obs, contacts=contacts)


class WrenchFeedforward:
    """b_capture of the law's current reference and the shift of each tick (module docstring)."""

    def __init__(self) -> None:
        self.b_capture: np.ndarray | None = None  # (6,) the equilibrium the reference wrenches balance
        self.shift = np.zeros((0, 6))  # (n, 6) [N], [N.m] this tick's change of the reference wrenches

    def captured(self, b: np.ndarray) -> None:
        self.b_capture = np.asarray(b, float).copy()

    def apply(self, obs: BalanceObservation, levers: np.ndarray, b: np.ndarray, points: Sequence[bool] = ()) -> BalanceObservation:
        """``obs`` as the law must see it now (``levers`` and ``points`` of ``obs.contacts`` in
        order, world; ``points``: see :func:`least_norm_change`)."""
        if self.b_capture is None or len(levers) == 0 or np.array_equal(b, self.b_capture):
            self.shift = np.zeros((len(levers), 6))  # at rest, nothing external: nothing to solve
            return obs
        self.shift = wrench_shift(levers, b, self.b_capture, points)
        return shifted_observation(obs, self.shift)
