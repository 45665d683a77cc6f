"""The native QP's limits, one per file, each giving its rows (mink's ``limits/``).

- :class:`JointLimits` — joint position and velocity limits (velocity damper), as q̈ bounds;
- :class:`TorqueLimits` — torque mode's ``|τ| ≤ τ_max`` rows on the :class:`FloatingBase` map,
  whose base rows are the under-actuation equality;
- :class:`ContactWrenchLimit` — torque mode's friction pyramid and CoP rows of one contact;
- :class:`LinearConstraint` — the protocol of the extra limits on q̈ a state adds.
"""

from fsm_balance.solver.limits.contact_wrench import ContactWrenchLimit
from fsm_balance.solver.limits.floating_base import FloatingBase
from fsm_balance.solver.limits.joint_limits import JointLimits
from fsm_balance.solver.limits.limit import Bounds, Constraint, Equality, LinearConstraint
from fsm_balance.solver.limits.torque_limits import TorqueLimits

__all__ = [
    "Bounds",
    "Constraint",
    "ContactWrenchLimit",
    "Equality",
    "FloatingBase",
    "JointLimits",
    "LinearConstraint",
    "TorqueLimits",
]
