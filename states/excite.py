"""``Excite``: a CoM sway that excites the contacts' compliance, for the online estimator (issue 13).

Standing still excites nothing: the estimator (:mod:`fsm_balance.balance.estimation`) updates an
axis only while its deflection varies, so without this state the first push meets the prior
belief. ``Excite`` moves the CoM target on a horizontal ellipse about where it started,

    c_target(t) = c_0 + e(t) A ∘ sin(ω t + φ),   ω = 2π / period,   φ = (π/2, 0, 0)

(x and y in quadrature: their excitations are uncorrelated, and every tilt and the normal axes
see load changes), with an envelope e(t) (a quintic smoothstep) that rises from 0 to 1 over
``ramp`` and falls back to 0 at the end, so the target's velocity and acceleration stay
continuous (the state hands c_target, ċ_target and c̈_target, differentiated exactly, to the com
task).

The sway's ZMP excursion is the CoM's times (1 + z ω² / g) (LIPM): on JVRC-1 (z ≈ 0.85 m) 1.5 cm
at 0.5 Hz moves the ZMP ~2.8 cm, at 1 Hz ~6.6 cm. Keep it inside the soles: a sole rolled onto its edge gives the
estimator no valid sample (``estimation.cop_margin``).

With the persistent balance running, the com task is handed to it (the sway becomes the
balance's moving CoM reference, as MetaTasks does) and the sway waits for the balance's first
capture (taken at rest); otherwise the task joins the QP. The state
completes ``settle`` after the ramp out (the target held at c_0, so that the balance's filtered
reference gets back to it before the task is released, where the reference stops), which
follows ``cycles`` full-amplitude periods or, with ``until_ready``, starts as soon as, past the
ramp in, every balanced contact's followed estimate is ready (:meth:`BalanceEstimation.ready`).

Example (YAML)::

    Identify:
      base: Excite
      amplitude: [0.015, 0.010, 0.0]   # [m]
      period: 2.0                      # [s]
      cycles: 1                        # at most (until_ready ramps out earlier)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fsm_balance.config.strict import Vec3, check, non_negative, positive
from fsm_balance.fsm.api import Ctl, running_balance
from fsm_balance.fsm.state import State, StateConfig

PHASE = np.array([0.5 * math.pi, 0.0, 0.0])  # [rad] x leads y by a quarter period: an ellipse


@dataclass(frozen=True, kw_only=True)
class ExciteConfig(StateConfig):
    amplitude: Vec3 = (0.015, 0.010, 0.0)  # [m] CoM sway amplitude per world axis
    period: float = field(default=2.0, metadata=check(positive))  # [s] one sway cycle
    cycles: int = field(default=1, metadata=check(positive))  # full-amplitude cycles before the ramp out
    ramp: float = field(default=0.5, metadata=check(positive))  # [s] envelope ramp in and out
    until_ready: bool = True  # ramp out as soon as the balance's followed estimates are all ready
    settle: float = field(default=0.5, metadata=check(non_negative))  # [s] the target held at c_0 after the ramp out
    stiffness: float = field(default=100.0, metadata=check(positive))  # [1/s^2] com task
    weight: float = field(default=1000.0, metadata=check(non_negative))  # com task weight (without the balance)


def smoothstep(u: float) -> tuple[float, float, float]:
    """Quintic smoothstep S(u) = 10u³ − 15u⁴ + 6u⁵ on [0, 1] and its first two derivatives in u:
    S, S' and S'' vanish at both ends (0 and 1), so the sway starts and ends at rest with no jump
    in acceleration."""
    u = min(max(u, 0.0), 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u * u), 30.0 * u * u * (1.0 - u) ** 2, 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)


@dataclass(frozen=True)
class Envelope:
    """e(t): 0 → 1 over ``ramp`` [s] from 0 (:func:`smoothstep`), held at 1, then 1 → 0 over ``ramp``
    from ``fall`` (≥ ``ramp``: the ramp out starts from the held level, so e, ė, ë stay continuous)."""

    ramp: float  # [s]
    fall: float = math.inf  # [s] start of the ramp out

    def at(self, t: float) -> tuple[float, float, float]:
        """(e, ė [1/s], ë [1/s²]) at ``t`` [s] since the state started."""
        r = self.ramp
        if t >= self.fall:
            S, dS, ddS = smoothstep((t - self.fall) / r)
            return 1.0 - S, -dS / r, -ddS / (r * r)
        S, dS, ddS = smoothstep(t / r)
        return S, dS / r, ddS / (r * r)

    def done(self, t: float) -> bool:
        """The ramp out has ended at ``t`` [s]."""
        return t >= self.fall + self.ramp


def sway(amplitude: np.ndarray, omega: float, envelope: Envelope, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Offset [m], velocity [m/s] and acceleration [m/s²] of the sway at ``t`` [s] (module docstring)."""
    e, de, dde = envelope.at(t)
    s, c = np.sin(omega * t + PHASE), np.cos(omega * t + PHASE)
    offset = e * amplitude * s
    velocity = amplitude * (de * s + e * omega * c)
    acceleration = amplitude * (dde * s + 2.0 * de * omega * c - e * omega * omega * s)
    return offset, velocity, acceleration


class Excite(State):
    """The identification sway (module docstring)."""

    Config = ExciteConfig

    def start(self, ctl: Ctl) -> None:
        cfg = self.config
        self.amplitude = np.array(cfg.amplitude, dtype=float)
        self.omega = 2.0 * math.pi / cfg.period
        self.envelope = Envelope(cfg.ramp, fall=cfg.ramp + cfg.cycles * cfg.period)
        self.elapsed = 0.0  # [s] of sway so far (it starts with the balance's first capture)
        self.task = ctl.new_task("com", f"{self.name}_com", {"weight": cfg.weight, "stiffness": cfg.stiffness})
        self.origin = np.array(self.task.target, dtype=float)  # [m] c_0: the CoM at the start
        self.balance = running_balance(ctl)
        if self.balance is not None:
            self.balance.follow_com(self.task)
        else:
            self.add_task(ctl, self.task)
        ctl.com_reference = self.origin.copy()
        self._set_target(0.0)

    def _set_target(self, t: float) -> None:
        offset, velocity, acceleration = sway(self.amplitude, self.omega, self.envelope, t)
        self.task.set_target(self.origin + offset)
        self.task.set_target_velocity(velocity)
        self.task.set_target_acceleration(acceleration)

    def _estimates_ready(self) -> bool:
        """The balance estimates its contacts and every followed estimate is ready (``until_ready``)."""
        return self.balance is not None and self.balance.estimation is not None and self.balance.estimation.ready()

    def run(self, ctl: Ctl) -> bool:
        if self.balance is not None and not self.balance.law.captured:
            return False  # the balance captures its reference at rest: the sway waits for it
        self.elapsed += ctl.dt
        env = self.envelope
        if self.config.until_ready and env.ramp <= self.elapsed < env.fall and self._estimates_ready():
            self.envelope = Envelope(env.ramp, fall=self.elapsed)
        self._set_target(self.elapsed)
        if not self.envelope.done(self.elapsed - self.config.settle):
            return False
        self.output("OK")
        return True

    def teardown(self, ctl: Ctl) -> None:
        if self.balance is not None:
            self.balance.release_com(self.task)


STATES = {"Excite": Excite}
