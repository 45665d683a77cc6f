"""Torque limits of torque mode: τ_min ≤ T_j x + bias_j ≤ τ_max (eq. 3.17–3.20).

Only joints with a finite effort limit get rows (upper rows first, then lower rows).
"""

from __future__ import annotations

import numpy as np

from fsm_balance.solver.limits.floating_base import FloatingBase
from fsm_balance.solver.limits.limit import Array, Constraint


class TorqueLimits:
    """``|τ| ≤ effort_limit`` [N.m] on the joints with a finite limit."""

    def __init__(self, effort_limit: Array) -> None:
        self._finite = np.isfinite(effort_limit)
        self._tau_max = np.asarray(effort_limit, dtype=float)[self._finite]  # [N.m]

    def constraint(self, dynamics: FloatingBase) -> Constraint:
        """``G x ≤ h`` for τ = T_j x + bias_j within ±τ_max."""
        Tj, bias = dynamics.joints()
        Tf, bf = Tj[self._finite], bias[self._finite]
        return Constraint(np.vstack([Tf, -Tf]), np.concatenate([self._tau_max - bf, self._tau_max + bf]))
