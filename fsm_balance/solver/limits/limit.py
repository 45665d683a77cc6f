"""What a QP limit gives: linear rows on the decision variable x (mink's ``Constraint(G, h)``).

The built-in limits of the native QP (:mod:`fsm_balance.solver.limits`) each compute their rows
from the tick's model; :class:`LinearConstraint` is the protocol for the extra limits a state or
a component adds through ``QPSolver.add_constraint`` (rows on q̈ only, e.g. the compliant
balance's predicted-wrench limits).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from fsm_balance.robot.model import RobotModel

Array = NDArray[np.float64]


class Constraint(NamedTuple):
    """Linear inequalities ``G x ≤ h``."""

    G: Array
    h: Array

    def placed(self, columns: slice, n: int) -> Constraint:
        """The same rows on an ``n``-variable x whose ``columns`` are this constraint's variables."""
        G = np.zeros((self.G.shape[0], n))
        G[:, columns] = self.G
        return Constraint(G, self.h)


class Equality(NamedTuple):
    """Linear equalities ``A x = b``."""

    A: Array
    b: Array


class Bounds(NamedTuple):
    """Box bounds ``lower ≤ x ≤ upper`` on a slice of x (kept as bounds: every solver takes them
    cheaper than rows)."""

    lower: Array
    upper: Array


class LinearConstraint(Protocol):
    """Extra inequality rows on q̈ added to the QP (``QPSolver.add_constraint``)."""

    name: str

    def rows(self, model: RobotModel) -> tuple[Array, Array]:
        """``(G (k, nv), h (k,))`` with ``G q̈ ≤ h`` for this tick."""
        ...


__all__ = ["Bounds", "Constraint", "Equality", "LinearConstraint"]
