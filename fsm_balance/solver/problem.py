"""The whole-body QP in matrix form (dense), as :func:`fsm_balance.solver.native.build_qp` returns it.

    min_x ½ xᵀ H x + gᵀ x   s.t.   A_eq x = b_eq,   G x ≤ h,   lb ≤ x ≤ ub        (eq. 3.4)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass
class QPProblem:
    """The QP in matrix form (dense); ``layout`` maps variable names to slices of x."""

    H: Array
    g: Array
    A_eq: Array
    b_eq: Array
    G: Array
    h: Array
    lb: Array
    ub: Array
    layout: dict[str, slice]

    @property
    def n(self) -> int:
        return int(self.g.shape[0])

    def objective(self, x: Array) -> float:
        return float(0.5 * x @ self.H @ x + self.g @ x)

    def violation(self, x: Array) -> float:
        """Largest constraint violation of x (equalities, inequalities, bounds)."""
        parts = [0.0]
        if self.A_eq.shape[0]:
            parts.append(float(np.abs(self.A_eq @ x - self.b_eq).max()))
        if self.G.shape[0]:
            parts.append(float((self.G @ x - self.h).max()))
        parts.append(float((self.lb - x).max()))
        parts.append(float((x - self.ub).max()))
        return max(parts)
