"""A two-foot reduced model and its closed-loop simulation under a push, for the constrained law.

The plant is the NONLINEAR reduced model of SPEC §2 (``model.py``) integrated by fixed-step RK4
as in ``demo.py``, here with the command held over each control period (a 200 Hz controller
sampling the state and the surface-frame wrenches, eq. W.1) and a push: a world force on the
CoM during a time window. Its springs are bilateral, so the CoP of a simulated wrench can leave
the sole: that excursion is what the constrained law is measured on.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fsm_balance.compliance.constrained_wrench import sole_wrenches
from fsm_balance.compliance.model import ContactModel, ReducedModel
from fsm_balance.compliance.so3 import Array
from fsm_balance.compliance.wrench import equilibrium_wrenches

Law = Callable[[Array, Array], Array]  # (x^Δ, surface-frame wrenches (n,6)) -> u


@dataclass(frozen=True)
class TwoFeet:
    """JVRC-1 standing on two compliant soles (SPEC §2), soles flat, z up.

    Geometry as measured in ``compliant_standing`` (benchmarks/README.md, "Physical bound"): mass,
    CoM height above the soles, feet at y = ±0.107 m, centroidal roll and pitch inertia (the yaw
    inertia is a guess: it barely matters here). Gains: that scenario's controller belief.
    """

    mass: float = 62.4  # [kg]
    inertia: tuple[float, float, float] = (11.9, 10.3, 2.0)  # body, about the CoM [kg m^2]
    com_height: float = 0.861  # CoM above the soles [m]
    foot_y: float = 0.107  # sole centre's lateral offset from the CoM [m]
    gains: tuple[float, float, float, float] = (2.5e4, 300.0, 500.0, 1.0)  # Kfp Kfd Ktp Ktd

    def model(self) -> ReducedModel:
        """The reduced model with the minimum-norm equilibrium reference wrench."""
        positions = [(0.0, self.foot_y, -self.com_height), (0.0, -self.foot_y, -self.com_height)]
        forces, moments = equilibrium_wrenches(self.mass, positions)
        kfp, kfd, ktp, ktd = self.gains
        contacts = [
            ContactModel(position=p, orientation=np.eye(3), Kfp=kfp, Kfd=kfd, Ktp=ktp, Ktd=ktd,
                         force=f, moment=t, name=name)
            for p, f, t, name in zip(positions, forces, moments, ("LeftFoot", "RightFoot"))
        ]  # fmt: skip
        return ReducedModel(self.mass, np.diag(self.inertia), contacts)


@dataclass(frozen=True)
class Push:
    """A world force on the CoM [N] from ``start`` for ``duration`` [s]."""

    force: tuple[float, float, float]
    start: float = 0.05  # [s]
    duration: float = 0.1  # [s]

    def at(self, t: float) -> Array:
        on = self.start <= t < self.start + self.duration
        return np.asarray(self.force, dtype=float) if on else np.zeros(3)


@dataclass(frozen=True)
class Trajectory:
    """Samples at the control ticks: time [s], error state, surface-frame wrenches, commands."""

    t: Array  # (k,)
    x: Array  # (k, nx)
    wrench: Array  # (k, n, 6) force [N], moment [N m] on the robot, each contact's frame
    u: Array  # (k, nu)

    def cop(self) -> Array:
        """(k, n, 2) CoP in each sole frame [m] (``Wrench.cop``: (−τ_y/f_z, τ_x/f_z))."""
        fz = self.wrench[..., 2]
        return np.stack([-self.wrench[..., 4] / fz, self.wrench[..., 3] / fz], axis=-1)


def simulate(plant: ReducedModel, law: Law, push: Push, *, duration: float = 1.5,
             control_dt: float = 0.005, substeps: int = 2) -> Trajectory:  # fmt: skip
    """RK4 of ``plant`` from its reference under ``law`` sampled every ``control_dt`` [s]."""
    h = control_dt / substeps
    ticks = int(round(duration / control_dt))

    def rhs(x: Array, u: Array, t: float) -> Array:
        s = plant.state(x)
        xdot = plant.rates(s, *plant.wrenches_at(s), u)
        xdot[6:9] += push.at(t) / plant.mass
        return xdot

    x = np.zeros(plant.nx)
    xs, ws, us = [], [], []
    for k in range(ticks + 1):
        w = sole_wrenches(plant, x)
        u = law(x, w)
        xs.append(x)
        ws.append(w)
        us.append(u)
        if k == ticks:
            break
        t = k * control_dt
        for j in range(substeps):
            tj = t + j * h
            k1 = rhs(x, u, tj)
            k2 = rhs(x + 0.5 * h * k1, u, tj + 0.5 * h)
            k3 = rhs(x + 0.5 * h * k2, u, tj + 0.5 * h)
            k4 = rhs(x + h * k3, u, tj + h)
            x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return Trajectory(np.arange(ticks + 1) * control_dt, np.array(xs), np.array(ws), np.array(us))
