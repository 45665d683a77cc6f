"""What the compliant balance law observes each tick: a typed snapshot the owner builds from ``ctl``.

Plain numpy, no robot model: the law and its tests need nothing else. Conventions (SPEC §1–§3):
the CoM, its velocity, the base orientation and rate come from the observed robot, world axes;
each contact's kinematics are relative to the CoM in base axes (eq. 5.1–5.4); each contact's
wrench is the measured wrench *on the robot*, world axes, about the surface origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def theta(R: np.ndarray) -> np.ndarray:
    """Θ(R) = ½ vec(R − Rᵀ) (SPEC §1): the small-angle rotation vector of R [rad]."""
    return 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


@dataclass(frozen=True)
class ContactObservation:
    """One balanced contact: CoM-frame kinematics (base axes) and its measured world wrench."""

    surface: str
    position: np.ndarray  # p [m] CoM -> contact
    rotation: np.ndarray  # R_cb, base <- contact
    velocity: np.ndarray  # ṗ [m/s]
    angular_velocity: np.ndarray  # ω_cb [rad/s]
    force: np.ndarray  # [N] on the robot, world axes
    moment: np.ndarray  # [N.m] on the robot, world axes, about the surface origin


@dataclass(frozen=True)
class BalanceObservation:
    """The reduced model's state (thesis §2.2) and what the law needs to capture a reference."""

    time: float  # [s]
    com: np.ndarray  # [m] world
    com_velocity: np.ndarray  # [m/s] world
    base_rotation: np.ndarray  # R, world <- base
    base_angular_velocity: np.ndarray  # ω [rad/s] world
    mass: float  # [kg]
    inertia: np.ndarray  # [kg.m^2] composite inertia about the CoM, base axes
    contacts: tuple[ContactObservation, ...]
    plan_com: np.ndarray  # [m] the QP robot's CoM: where the CoM PD task starts at a capture
    plan_base_rotation: np.ndarray  # the QP robot's base orientation: where the base PD task starts

    @property
    def surfaces(self) -> tuple[str, ...]:
        return tuple(c.surface for c in self.contacts)

    def contact(self, surface: str) -> ContactObservation:
        for c in self.contacts:
            if c.surface == surface:
                return c
        raise KeyError(f"no observed contact '{surface}' (observed: {list(self.surfaces)})")

    def normal_load(self) -> float:
        """Σ f_z [N] of the observed contacts (world z)."""
        return float(sum(c.force[2] for c in self.contacts))
