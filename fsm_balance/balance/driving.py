"""What a balance law's owner does with ``ctl``: build the observation, release and restore the
kinematic contact rows of the contacts the law commands, check sensors at load time.

Shared by the balance states (and, next, a persistent balance component) so the laws themselves
stay free of the controller.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from fsm_balance.balance.observation import BalanceObservation, ContactObservation
from fsm_balance.errors import ConfigError
from fsm_balance.fsm.api import Ctl

Wrench = tuple[np.ndarray, np.ndarray]  # (force [N], moment [N.m]), world axes


class ContactFrame(Protocol):
    """A contact task's CoM-frame kinematics (``contact_acceleration``, eq. 5.1–5.4)."""

    def com_frame_state(self, model: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...


class CompositeInertia:
    """The composite rigid-body inertia about the CoM [kg.m^2] (world axes) of a pinocchio model,
    computed on its own ``pin.Data`` so the robot model's cached kinematics are left untouched."""

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.data = model.createData()

    def __call__(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        pin.ccrba(self.model, self.data, q, v)
        return self.data.Ig.inertia.copy()


def observe(ctl: Ctl, frames: Mapping[str, ContactFrame], surfaces: Iterable[str], world_wrench: Callable[[str], Wrench], *,
            measured_kinematics: bool, base_frame: str, inertia: CompositeInertia) -> BalanceObservation:
    """The law's observation now: CoM, base and rates from the observed robot (``ctl.real``), the
    contacts' CoM-frame kinematics from the QP robot (thesis fig. 3.7) or, with
    ``measured_kinematics``, the observed one; ``world_wrench(surface)`` the measured wrenches."""
    real = ctl.real
    R = real.base_rotation()
    contacts = []
    for s in surfaces:
        p, R_cb, pd, w_cb = frames[s].com_frame_state(real if measured_kinematics else None)
        f, t = world_wrench(s)
        contacts.append(ContactObservation(s, p, R_cb, pd, w_cb, f, t))
    return BalanceObservation(ctl.time, real.com().copy(), real.com_velocity().copy(), R, R @ real.v[3:6], real.mass,
                              R.T @ inertia(real.q, real.v) @ R, tuple(contacts), ctl.robot.com().copy(),
                              ctl.robot.frame_pose(base_frame)[0].copy())


def release(ctl: Ctl, surfaces: Iterable[str], dof: tuple[float, ...] = (0.0,) * 6) -> None:
    """Free the kinematic contact rows of ``surfaces`` (mc_rtc contact dof; 0 = free)."""
    for s in surfaces:
        if ctl.solver.has_contact(s):
            ctl.solver.contact(s).set_dof(dof)


def restore(ctl: Ctl, surfaces: Iterable[str]) -> None:
    """Give ``surfaces`` back their contact as the controller declares it."""
    for s in surfaces:
        spec = next((c for c in ctl.contacts.values() if c.robot_surface == s), None)
        if spec is not None and ctl.solver.has_contact(s):
            ctl.solver.remove_contact(s)
            ctl.solver.add_contact(spec)


def check_force_sensors(definition: Any, library: Any, surfaces: Iterable[str], why: str) -> None:
    """Load time (``fsm-balance check``): every surface has a force sensor, else a ConfigError at
    the state's ``contacts`` key."""
    module = library.ctx.services.get("module")
    if module is None:
        return
    sensed = {fs.surface for fs in module.config.force_sensors.values()}
    for s in surfaces:
        if s not in sensed:
            raw = definition.raw.get("contacts")
            raise ConfigError(f"surface '{s}' has no force sensor; {why}", mark=getattr(raw, "mark", definition.mark),
                              path=f"states.{definition.name}.contacts")
