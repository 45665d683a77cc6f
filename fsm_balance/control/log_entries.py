"""The controller's own log entries (mc_rtc's ``MCController`` logs of q, alpha, tau, CoM, ...).

:func:`log_core` registers, once, what every run logs; :func:`log_contact` the metrics of one
contact while it is in the contact set (the controller removes them with the contact);
:func:`log_sensor` the measured wrench of a force sensor. Tasks log themselves while they are in
the solver (:meth:`fsm_balance.solver.task.Task.add_to_logger`). Entity names and units are
those of the layout in :mod:`fsm_balance.log.recorder`.

A getter returning None means "no sample this tick" (a gap in the log).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from fsm_balance.fsm.state import ContactSpec

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller

XYZ = ("x", "y", "z")
POSE = ("x", "y", "z", "roll", "pitch", "yaw")


def rpy_from_quaternion(q: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) [rad], ZYX (R = Rz Ry Rx as pinocchio's rpy), from a quaternion xyzw."""
    x, y, z, w = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def _pose(q: np.ndarray) -> tuple[float, ...]:
    """Floating base (x, y, z [m], roll, pitch, yaw [rad]) of a pinocchio configuration."""
    return (float(q[0]), float(q[1]), float(q[2]), *rpy_from_quaternion(q[3:7]))


def log_core(ctl: Controller) -> None:
    """Joints, floating base, CoM, QP status, timings and pushes (registered once, by the controller)."""
    add = ctl.logger.add
    nj = ctl.real.nv - 6
    add(ctl, "joints/q", lambda: ctl.observation.q[7:], unit="rad", size=nj)
    add(ctl, "joints/v", lambda: ctl.observation.v[6:], unit="rad/s", size=nj)
    add(ctl, "joints/q_cmd", lambda: ctl.q[7:], unit="rad", size=nj)
    add(ctl, "joints/v_cmd", lambda: ctl.v[6:], unit="rad/s", size=nj)
    add(ctl, "joints/tau_qp", lambda: ctl.solver.last.tau, unit="N.m", size=nj)
    if ctl.observation.tau is not None:
        add(ctl, "joints/tau", lambda: ctl.observation.tau, unit="N.m", size=nj)
    add(ctl, "base/measured", lambda: _pose(ctl.observation.q), unit="m, rad", labels=POSE)
    add(ctl, "base/control", lambda: _pose(ctl.q), unit="m, rad", labels=POSE)
    add(ctl, "com/measured", ctl.real.com, unit="m", labels=XYZ)
    add(ctl, "com/control", ctl.robot.com, unit="m", labels=XYZ)
    add(ctl, "com/velocity", ctl.real.com_velocity, unit="m/s", labels=XYZ)
    add(ctl, "com/reference", lambda: ctl.com_reference, unit="m", labels=XYZ)
    add(ctl, "com/error", lambda: None if ctl.com_reference is None else ctl.real.com() - ctl.com_reference,
        unit="m", labels=XYZ)
    add(ctl, "com/error/norm_xy", lambda: ctl.com_error, unit="m")
    add(ctl, "qp/success", lambda: 1.0 if ctl.solver.last.success else 0.0)
    add(ctl, "qp/failures", lambda: ctl.qp_failures)
    metrics = ctl.metrics
    add(ctl, "perf/qp_ms", lambda: metrics.qp_ms.last, unit="ms")
    add(ctl, "perf/sim_ms", lambda: metrics.sim_ms.last, unit="ms")
    add(ctl, "perf/tick_ms", lambda: metrics.tick_ms.last, unit="ms")  # the previous tick's
    add(ctl, "pushes/force", lambda: push_force(ctl), unit="N", labels=XYZ)


def push_force(ctl: Controller) -> np.ndarray:
    """Sum of the forces [N] of the pushes acting at this tick's time (its observation's)."""
    t = ctl.observation.time
    total = np.zeros(3)
    for p in ctl.pushes:
        if p.time <= t + 1e-12 and t < p.time + p.duration - 1e-12:
            total += p.force
    return total


def log_sensor(ctl: Controller, surface: str) -> None:
    """The measured wrench of a force sensor (environment on robot, surface frame, about its origin)."""
    def wrench(i: int) -> np.ndarray | None:
        w = ctl.observation.wrenches.get(surface)
        return None if w is None else w[i]

    ctl.logger.add(ctl, f"contacts/{surface}/force", lambda: wrench(0), unit="N", labels=XYZ)
    ctl.logger.add(ctl, f"contacts/{surface}/moment", lambda: wrench(1), unit="N.m", labels=XYZ)


def log_contact(ctl: Controller, contact: ContactSpec) -> None:
    """CoP, margin, friction ratio and the QP's wrench of a contact, under ``contact`` as the source."""
    s = contact.robot_surface
    add = ctl.logger.add
    samples = ctl.contact_samples

    def sample_cop() -> np.ndarray | None:
        c = samples.get(s)
        return None if c is None else c.cop

    def sample_margin() -> float | None:
        c = samples.get(s)
        return None if c is None else c.cop_margin

    def sample_ratio() -> float | None:
        c = samples.get(s)
        return None if c is None else (c.friction_ratio if math.isfinite(c.friction_ratio) else math.nan)  # lifted: NaN

    def qp(rows: slice) -> np.ndarray | None:
        w = ctl.solver.last.wrenches.get(s)
        return None if w is None else w[rows]

    def qp_normal_error() -> float | None:
        w = ctl.solver.last.wrenches.get(s)
        if w is None:
            return None
        measured = ctl.observation.wrenches.get(s)
        return float(measured[0][2] - w[2]) if measured is not None else math.nan

    add(contact, f"contacts/{s}/cop", sample_cop, unit="m", labels=("x", "y"))
    add(contact, f"contacts/{s}/cop_margin", sample_margin, unit="m")
    add(contact, f"contacts/{s}/friction_ratio", sample_ratio)
    add(contact, f"contacts/{s}/qp/force", lambda: qp(slice(0, 3)), unit="N", labels=XYZ)
    add(contact, f"contacts/{s}/qp/moment", lambda: qp(slice(3, 6)), unit="N.m", labels=XYZ)
    add(contact, f"contacts/{s}/qp/normal_force_error", qp_normal_error, unit="N")
