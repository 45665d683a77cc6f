"""Small motion profiles shared by states that move a surface (AddContact, RemoveContact)."""

from __future__ import annotations


def ramped_travel(t: float, velocity: float, ramp: float) -> tuple[float, float]:
    """(distance [m], speed [m/s]) after ``t`` [s] of a move reaching ``velocity`` linearly in ``ramp`` [s]."""
    if ramp <= 0.0 or t >= ramp:
        return velocity * (t - 0.5 * ramp if ramp > 0.0 else t), velocity
    return 0.5 * velocity * t * t / ramp, velocity * t / ramp
