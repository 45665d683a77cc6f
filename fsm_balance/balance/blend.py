"""The switch blend: from the previous controller's commands to the new one's after a re-capture.

Re-capturing (the contact set changed, or a tuning change) resets x^Δ, z^Δ and the PD targets and
changes K, which would step every contact-acceleration target (and q̈) at the switch. Over
``duration`` [s] the commands move with the smoothstep weight a(τ) = τ²(3 − 2τ) (zero rate at
both ends), τ = (t + dt − t_switch) / duration:

- a contact in both sets: u = (1 − a) u_old + a u_new (CoM frame; eq. 5.5–5.6 is affine in u, so
  this equals blending the world targets);
- a contact new to the set: its world target is a × (the new one's), starting from the zero
  acceleration its rigid contact constraint imposed;
- the CoM and base PD targets (eq. 5.7–5.8): the previous targets at the switch tick, then the
  interpolation at a(τ) (the base's along the geodesic).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fsm_balance.balance.feedback import Feedback


def smoothstep(tau: float) -> float:
    """τ²(3 − 2τ) of τ clipped to [0, 1]: 0 → 0, 1 → 1, zero slope at both ends."""
    t = min(1.0, max(0.0, tau))
    return t * t * (3.0 - 2.0 * t)


@dataclass(frozen=True)
class PDTargets:
    """Targets of the CoM and base-orientation PD tasks (eq. 5.7–5.8)."""

    com: np.ndarray  # [m] world
    base_rotation: np.ndarray  # world <- base


@dataclass(frozen=True)
class SwitchBlend:
    """A running blend from ``previous`` (its law and PD targets) to the new ones."""

    previous: Feedback
    previous_targets: PDTargets
    targets: PDTargets  # the new controller's
    start: float  # [s] the re-capture's time
    duration: float  # [s] > 0

    def weight(self, time: float, dt: float) -> float:
        """a(τ) of the commands computed at ``time`` [s] (they act over [time, time + dt])."""
        return smoothstep((time + dt - self.start) / self.duration)

    def done(self, time: float, dt: float) -> bool:
        return (time + dt - self.start) / self.duration >= 1.0

    def mix(self, old: dict[str, np.ndarray], new: dict[str, np.ndarray], a: float) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """(u per surface, world-target scale per surface) at weight ``a``; see the module docstring."""
        u, scale = {}, {}
        for s, u_new in new.items():
            if s in old:
                u[s], scale[s] = (1.0 - a) * old[s] + a * u_new, 1.0
            else:
                u[s], scale[s] = u_new, a
        return u, scale

    def pd_targets(self, a: float) -> PDTargets:
        p, n = self.previous_targets, self.targets
        R = p.base_rotation @ pin.exp3(a * pin.log3(p.base_rotation.T @ n.base_rotation))
        return PDTargets((1.0 - a) * p.com + a * n.com, R)
