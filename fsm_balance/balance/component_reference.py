"""The balance component's moving CoM reference c*(t) and the observation seen from it.

A motion state's ``com`` task (tasks/com.py) does not pull the CoM in the QP while the balance
component runs: it hands its target to :class:`MovingReference`, which integrates the motion the
task's PD would have asked of the CoM,

    ṫ  = (c_target − t) / T,   T = 1/√k                             (the target, smoothed)
    c̈* = k (t − c*) + d (ċ_target − ċ*) + c̈_target                   (the task's a_des, eq. 5.7)

with the task's stiffness k [1/s²] and damping d [1/s], semi-implicit Euler at the control
period. The first-order filter on a stepped target keeps c̈* continuous: the PD alone would
step it by k·(c_target − c*) when a state starts (0.5 m/s² for a 5 cm shift at k = 10), which
moves the CoP by ~c̈* h/g ≈ 4 cm at once, to the sole's edge; with the filter c̈* rises from 0. δ(t) = c*(t) − c*(0) is the reference's displacement since the component started.

The law then linearises around the moving reference without being changed itself:
:func:`relative_observation` expresses the observation in the frame that moves with δ,

    c ← c − δ,  ċ ← ċ − ċ*,  p_i ← p_i + Rᵀ δ,  ṗ_i ← ṗ_i + Rᵀ ċ*,  c_plan ← c_plan − δ

(p_i, ṗ_i: contact i's CoM-frame position and velocity, base axes; wrenches unchanged), so
x^Δ = (c − c*(t), …, ċ − ċ*(t), per contact p − p*(t), …) with p*(t) = p*_capture − Rᵀ(δ(t) − δ_capture).
A capture linearises the reduced model on the real geometry (:func:`true_geometry`: the lever
arms from the reference CoM at that moment) and stores its reference in the moving frame
(:func:`relative_reference`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Protocol

import numpy as np

from fsm_balance.balance.feedback import BalanceReference
from fsm_balance.balance.observation import BalanceObservation
from fsm_balance.balance.wrench_feedforward import equilibrium_matrix, least_norm_change


class CoMTarget(Protocol):
    """What a handed-over com task gives: its target, rate and gains (tasks/com.py)."""

    target: np.ndarray  # [m] world
    target_velocity: np.ndarray  # [m/s]
    target_acceleration: np.ndarray  # [m/s^2]
    stiffness: float  # [1/s^2]
    damping: float  # [1/s]


class MovingReference:
    """c*(t), ċ*(t), c̈*(t) following the com tasks handed over (the last one handed wins)."""

    def __init__(self, start: np.ndarray) -> None:
        self.origin = np.array(start, dtype=float)  # [m] c*(0)
        self.position = self.origin.copy()  # [m] c*
        self.velocity = np.zeros(3)  # [m/s] ċ*
        self.acceleration = np.zeros(3)  # [m/s^2] c̈*
        self.sources: list[CoMTarget] = []
        self.smoothed: np.ndarray | None = None  # [m] the followed target after the filter (None: not following)

    @property
    def offset(self) -> np.ndarray:
        """δ = c* − c*(0) [m]."""
        return self.position - self.origin

    @property
    def moving(self) -> bool:
        return bool(self.sources) or float(np.linalg.norm(self.velocity)) > 0.0

    def follow(self, task: CoMTarget) -> None:
        self.sources.append(task)
        self.smoothed = self.position.copy()

    def release(self, task: CoMTarget) -> None:
        """The task's state ended: the reference stops where it is (velocity and acceleration to 0)."""
        if task in self.sources:
            self.sources.remove(task)
        if not self.sources:
            self.velocity = np.zeros(3)
            self.acceleration = np.zeros(3)
            self.smoothed = None

    def step(self, dt: float) -> None:
        """Advance by ``dt`` [s] towards the current source's target."""
        if not self.sources:
            return
        t = self.sources[-1]
        target = np.asarray(t.target, float)
        if self.smoothed is None:
            self.smoothed = self.position.copy()
        if t.stiffness > 0.0:
            self.smoothed = self.smoothed + (target - self.smoothed) * min(1.0, dt * np.sqrt(t.stiffness))
        self.acceleration = (t.stiffness * (self.smoothed - self.position)
                             + t.damping * (np.asarray(t.target_velocity, float) - self.velocity)
                             + np.asarray(t.target_acceleration, float))
        self.velocity = self.velocity + self.acceleration * dt
        self.position = self.position + self.velocity * dt


def relative_observation(obs: BalanceObservation, offset: np.ndarray, velocity: np.ndarray) -> BalanceObservation:
    """``obs`` in the frame moving with the reference (module docstring); ``offset`` δ [m],
    ``velocity`` ċ* [m/s], world axes."""
    Rt = obs.base_rotation.T
    contacts = tuple(dataclasses.replace(c, position=c.position + Rt @ offset, velocity=c.velocity + Rt @ velocity)
                     for c in obs.contacts)
    return dataclasses.replace(obs, com=obs.com - offset, com_velocity=obs.com_velocity - velocity,
                               plan_com=obs.plan_com - offset, contacts=contacts)


def around(obs: BalanceObservation, com: np.ndarray) -> BalanceObservation:
    """``obs`` with its CoM at ``com`` [m] and the contacts' CoM-frame positions measured from it:
    a re-linearisation keeps the current reference CoM (the tracking error is not forgotten)."""
    Rt = obs.base_rotation.T
    shift = Rt @ (obs.com - np.asarray(com, float))
    contacts = tuple(dataclasses.replace(c, position=c.position + shift) for c in obs.contacts)
    return dataclasses.replace(obs, com=np.array(com, dtype=float), contacts=contacts)


def with_base_rotation(obs: BalanceObservation, rotation: np.ndarray) -> BalanceObservation:
    """``obs`` with its base orientation taken as ``rotation`` (world <- base) and every base-axes
    quantity re-expressed in it (M = rotationᵀ R: the contacts' CoM-frame kinematics, the
    inertia), so the world geometry is unchanged: a re-linearisation keeps the reference base
    orientation R* as :func:`around` keeps the reference CoM. Taking the observed R instead makes
    a transient tilt of the base during a motion the law's setpoint from then on (a CoM sway left
    R* 14 mrad off and the CoM 12 mm off at rest, against the base PD target)."""
    M = np.asarray(rotation, float).T @ obs.base_rotation
    contacts = tuple(dataclasses.replace(c, position=M @ c.position, rotation=M @ c.rotation, velocity=M @ c.velocity,
                                         angular_velocity=M @ c.angular_velocity) for c in obs.contacts)
    return dataclasses.replace(obs, base_rotation=np.array(rotation, dtype=float), inertia=M @ obs.inertia @ M.T,
                               contacts=contacts)


def true_geometry(obs: BalanceObservation, offset: np.ndarray) -> BalanceObservation:
    """The inverse of :func:`relative_observation` for the CoM and the contact positions (the
    reduced model's lever arms are the real ones); ``plan_com`` stays relative."""
    Rt = obs.base_rotation.T
    contacts = tuple(dataclasses.replace(c, position=c.position - Rt @ offset) for c in obs.contacts)
    return dataclasses.replace(obs, com=obs.com + offset, contacts=contacts)


def relative_reference(reference: BalanceReference, offset: np.ndarray, rotation: np.ndarray) -> BalanceReference:
    """A reference captured on :func:`true_geometry` back in the moving frame: c* − δ, p* + Rᵀ δ
    (``rotation`` R, world <- base, of the capture)."""
    shift = rotation.T @ offset
    kinematics = {s: (p + shift, R) for s, (p, R) in reference.kinematics.items()}
    return dataclasses.replace(reference, com=reference.com - offset, kinematics=kinematics)


def balanced_wrenches(levers: np.ndarray, forces: np.ndarray, moments: np.ndarray,
                      b: np.ndarray, points: Sequence[bool] = ()) -> tuple[np.ndarray, np.ndarray]:
    """The reference wrenches of a re-linearisation: the current ones (``forces``, ``moments``
    (n, 3) [N], [N.m], on the robot, world axes, about each contact's origin) corrected, least
    norm, to the equilibrium ``b`` of the reference CoM moving with c̈* and the external wrenches
    (:func:`~fsm_balance.balance.wrench_feedforward.equilibrium_rhs`),

        Σ f_i = m (c̈* − g) − Σ_e f_e,   Σ (l_i × f_i + τ_i) = −Σ_e (l_e × f_e + τ_e)   (l_i = ``levers``: CoM -> contact [m], world)

    — not the measured wrenches, which a push or the motion itself would bias. ``points[i]`` True:
    contact i is a point, corrected by a force only (a moment there would fault the reduced model,
    which has Ktp = 0 on it)."""
    w = np.hstack([forces, moments])  # (n, 6)
    w = w + least_norm_change(levers, np.asarray(b, float) - equilibrium_matrix(levers) @ w.ravel(), points)
    return w[:, :3], w[:, 3:]
