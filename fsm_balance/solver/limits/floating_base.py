"""The torque-mode dynamics: generalized forces as an affine map of x, and the floating-base rows.

With x = [q̈, f_1 … f_nc] (the wrench variables of the contacts without a measured wrench)::

    τ_full = M q̈ + h − Σ_measured J_cᵀ f_meas − Σ_variable J_cᵀ f  =  T x + bias      (eq. 3.15)

The base is not actuated, so its six rows are the equality ``T_B x = −bias_B`` (eq. 3.16); the
joint rows are τ, which the torque limits bound (:mod:`.torque_limits`) and ``torque_cost``
penalises.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.limits.limit import Array, Equality


@dataclass(frozen=True)
class FloatingBase:
    """``τ_full = T x + bias`` of one tick (see the module docstring)."""

    T: Array  # (nv, n)
    bias: Array  # (nv,) [N, N.m]

    @classmethod
    def of(cls, model: RobotModel, contacts: Sequence[Contact], wrench_columns: dict[str, slice], n: int) -> FloatingBase:
        """The map at the model's state; ``wrench_columns`` are the variable wrenches' slices of x."""
        nv = model.nv
        M, bias = model.mass_matrix(), model.nonlinear_effects()
        for c in contacts:
            if c.measured_wrench is not None:
                bias = bias - c.local_jacobian(model).T @ np.asarray(c.measured_wrench, dtype=float)
        T = np.zeros((nv, n))
        T[:, :nv] = M
        for c in contacts:
            if c.surface in wrench_columns:
                T[:, wrench_columns[c.surface]] = -c.local_jacobian(model).T
        return cls(T, bias)

    def equality(self) -> Equality:
        """The under-actuation rows ``τ_base = 0`` (eq. 3.16)."""
        return Equality(self.T[:6], -self.bias[:6])

    def joints(self) -> tuple[Array, Array]:
        """``(T_j, bias_j)`` with τ = T_j x + bias_j [N.m]."""
        return self.T[6:], self.bias[6:]
