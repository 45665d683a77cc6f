"""Sensor faults applied to the simulator's observation, before the observer sees it.

:func:`corrupt` returns a copy of a :class:`~fsm_balance.sim.simulator.SimState` with the active
sensor faults applied (see :mod:`fsm_balance.faults.config` for the kinds): the F/T reading of
the target surface NaN (``ft_nan``), absent (``ft_dropout``) or the sample taken at the fault's
start (``sensor_freeze``); white noise on the base orientation and angular velocity
(``imu_noise``) or on joint angles (``encoder_noise``). ``qp_fail`` and ``joint_stuck`` act
elsewhere (the solve path and the simulator's command).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from fsm_balance.faults.config import FaultConfig
from fsm_balance.sim.ft_sensors import Wrench
from fsm_balance.sim.scene_info import PinocchioLayout
from fsm_balance.sim.simulator import SimState


def rotate_xyzw(quat: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """The unit quaternion (x, y, z, w) ``quat`` turned by the rotation vector ``angle`` [rad]
    (world side: q' = exp(angle / 2) ⊗ q)."""
    half = 0.5 * np.linalg.norm(angle)
    axis = angle / (2.0 * half) if half > 0.0 else np.zeros(3)
    dv, dw = axis * np.sin(half), np.cos(half)
    v, w = quat[:3], quat[3]
    out = np.concatenate([dw * v + w * dv + np.cross(dv, v), [dw * w - dv @ v]])
    return out / np.linalg.norm(out)


def corrupt(state: SimState, active: Sequence[FaultConfig], frozen: Mapping[str, Wrench], layout: PinocchioLayout,
            rng: np.random.Generator) -> SimState:
    """``state`` with the ``active`` sensor faults applied; ``frozen`` the wrench of each frozen
    surface taken when its ``sensor_freeze`` started."""
    if not active:
        return state
    wrenches = dict(state.wrenches)
    q, v = state.q.copy(), state.v.copy()
    for fault in active:
        if fault.kind == "ft_nan" and fault.target in wrenches:
            wrenches[fault.target] = Wrench(np.full(3, np.nan), np.full(3, np.nan))
        elif fault.kind == "ft_dropout":
            wrenches.pop(fault.target, None)
        elif fault.kind == "sensor_freeze" and fault.target in frozen:
            wrenches[fault.target] = frozen[fault.target]
        elif fault.kind == "imu_noise":
            q[3:7] = rotate_xyzw(q[3:7], rng.normal(0.0, fault.std, 3))
            v[3:6] += rng.normal(0.0, fault.std, 3)
        elif fault.kind == "encoder_noise":
            single = layout.nq_joint == 1
            names = [n for n, s in zip(layout.joint_names, single) if s and fault.target in (None, n)]
            idx = np.array([layout.idx_q[layout.joint_names.index(n)] for n in names], int)
            q[idx] += rng.normal(0.0, fault.std, idx.size)
    return dataclasses.replace(state, q=q, v=v, wrenches=wrenches)
