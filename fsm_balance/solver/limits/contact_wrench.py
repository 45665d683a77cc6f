"""The contact-wrench limit of torque mode: the admissible wrenches of one contact surface.

On the contact's surface-frame wrench variable f = (force, torque) [N, N.m] (the environment on
the robot, about the surface origin): ``f_z ≥ min_force``, the inscribed friction pyramid
``|f_x|, |f_y| ≤ (μ/√2) f_z`` and, when the contact has ``cop``, the CoP inside the surface
rectangle ``|τ_x| ≤ (W/2) f_z``, ``|τ_y| ≤ (L/2) f_z`` — :func:`fsm_balance.mechanics.wrench_cone`'s
rows, in its order. A point contact (``Contact.point``) gets a zero rectangle and the yaw rows:
its moment is zero, a force only.
"""

from __future__ import annotations

from dataclasses import dataclass

from fsm_balance.errors import SolverError
from fsm_balance.mechanics import wrench_cone
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.limits.limit import Constraint


@dataclass(frozen=True)
class ContactWrenchLimit:
    """The wrench cone of one contact (see the module docstring)."""

    surface: str
    friction: float  # Coulomb μ
    half_extents: tuple[float, float] | None  # [m] (L/2, W/2) of the CoP rectangle; None: no CoP rows
    min_force: float  # [N]

    @classmethod
    def of(cls, contact: Contact) -> ContactWrenchLimit:
        half_extents = None
        if contact.point:
            half_extents = (0.0, 0.0)  # a point: the CoP rows of a zero rectangle, no moment
        elif contact.cop:
            half_extents = (0.5 * contact.size[0], 0.5 * contact.size[1])
            if half_extents[0] <= 0.0 or half_extents[1] <= 0.0:
                raise SolverError(f"contact '{contact.surface}': CoP constraints need a positive size, got {contact.size}")
        return cls(contact.surface, contact.friction, half_extents, contact.min_force)

    def constraint(self) -> Constraint:
        """``G f ≤ h`` on the contact's 6 wrench variables."""
        point = self.half_extents == (0.0, 0.0)  # its yaw rows make τ_z = 0 too
        G, h = wrench_cone(friction=self.friction, half_extents=self.half_extents, min_force=self.min_force, yaw=point)
        return Constraint(G, h)
