"""The compliant law's contact limits: its LQR command projected onto admissible contact wrenches.

The thesis' first item of future work inside the law itself (``compliance/constrained.py``,
eq. C.1–C.2): at each capture, next to the gain, a :class:`ConstrainedLqr` is built on the same
reduced model, trade-off and Riccati solution; every tick, after u = −K_y y^Δ (eq. 2.28), the
command is replaced by

    u = argmin (u − u_lqr)ᵀ H (u − u_lqr)   s.t. every contact's predicted wrench admissible   (C.1–C.2)

with the wrench of each contact *measured* now, in its own frame (W.1: w_i = (R_cᵀ f_i, R_cᵀ t_i),
R_c = R R_cb from the observation). The admissible set of a contact (``mechanics.wrench_cone``):
f_z ≥ ``min_force``, the friction pyramid of ``friction``, the CoP in the surface rectangle
(the robot module's half extents, shrunk by ``margin`` on every side) and, with ``yaw``, the
torsional rows. A tick whose LQR command already satisfies every row returns it unchanged.

Off by default (no key set: no rows, the law is the plain LQR).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from fsm_balance.balance.observation import BalanceObservation
from fsm_balance.compliance import ReducedModel, TradeOff
from fsm_balance.compliance.constrained import ConstrainedCommand, ConstrainedConfig, ConstrainedLqr, ContactLimits
from fsm_balance.compliance.lqr import Form, LqrSolution
from fsm_balance.config.strict import check, non_negative, positive
from fsm_balance.errors import ModelError

STATUS_CODE = {"inactive": 0, "optimal": 1, "softened": 2, "failed": 3}  # the logged balance/limits/status


@dataclass(frozen=True, kw_only=True)
class LimitsConfig:
    """Which contact limits the law keeps (eq. C.2) and over which horizon; nothing set: none."""

    friction: float | None = field(default=None, metadata=check(positive))  # Coulomb μ; None: no friction rows
    cop: bool = False  # the CoP inside each surface's rectangle (robot module half extents)
    min_force: float = field(default=0.0, metadata=check(non_negative))  # [N] floor on every normal force
    yaw: bool = False  # torsional rows (need friction and cop)
    margin: float = field(default=0.0, metadata=check(non_negative))  # [m] the CoP rectangle shrunk by this per side
    horizon: tuple[float, ...] = field(default=(0.02, 0.05, 0.1), metadata=check(positive))  # [s] points τ_k of (C.2)
    cost_horizon: float | None = field(default=None, metadata=check(positive))  # [s] T of H (C.1); None: the last τ_k

    def __check__(self) -> list[tuple[str, str]]:
        if self.yaw and (self.friction is None or not self.cop):
            return [("yaw", "the yaw rows need friction and cop")]
        if not self.horizon:
            return [("horizon", "one or more horizon points [s]")]
        return []

    @property
    def any(self) -> bool:
        """True when the law has rows to keep (friction, CoP or a positive normal-force floor)."""
        return self.friction is not None or self.cop or self.min_force > 0.0

    def contact(self, half_extents: tuple[float, float] | None) -> ContactLimits:
        """One surface's admissible set; ``half_extents`` [m] its rectangle (needed with ``cop``)."""
        rect = None
        if self.cop:
            if half_extents is None:
                raise ModelError("limits.cop needs the surface's half extents")
            rect = (half_extents[0] - self.margin, half_extents[1] - self.margin)
            if min(rect) <= 0.0:
                raise ModelError(f"limits.margin {self.margin} m leaves no CoP rectangle of {half_extents}")
        return ContactLimits(friction=self.friction, half_extents=rect, min_force=self.min_force, yaw=self.yaw)


def build_limits(config: LimitsConfig, model: ReducedModel, solution: LqrSolution, P: np.ndarray, trade: TradeOff,
                 half_extents: Sequence[tuple[float, float] | None], *, form: Form, dt: float) -> ConstrainedLqr | None:
    """The projection of eq. C.1–C.2 for one capture (None when ``config`` keeps no limit)."""
    if not config.any:
        return None
    return ConstrainedLqr(model, solution, P, [config.contact(h) for h in half_extents], trade, form=form, dt=dt,
                          config=ConstrainedConfig(horizon=config.horizon, cost_horizon=config.cost_horizon))


def surface_wrenches(obs: BalanceObservation, surfaces: Sequence[str]) -> np.ndarray:
    """(n,6) measured wrench on the robot of each contact in its own frame (eq. W.1), R_c = R R_cb."""
    out = np.empty((len(surfaces), 6))
    for i, s in enumerate(surfaces):
        c = obs.contact(s)
        R_c = obs.base_rotation @ c.rotation
        out[i, :3] = R_c.T @ c.force
        out[i, 3:] = R_c.T @ c.moment
    return out


@dataclass(frozen=True)
class LimitsOutcome:
    """One tick's projection: the LQR command, the projected one and the wall time."""

    u_lqr: np.ndarray  # (nu,) −K_y y^Δ (clipped to max_acceleration when set)
    command: ConstrainedCommand
    ms: float  # [ms] wall time of the projection (rows and QP)


def project_command(limits: ConstrainedLqr, obs: BalanceObservation, surfaces: Sequence[str], x: np.ndarray,
                    u_lqr: np.ndarray) -> LimitsOutcome:
    """Eq. C.1–C.2 at x^Δ with this tick's measured surface-frame wrenches."""
    t0 = time.perf_counter()
    cmd = limits.command(x, u_lqr, surface_wrenches(obs, surfaces))
    return LimitsOutcome(u_lqr, cmd, (time.perf_counter() - t0) * 1e3)


class LimitStats:
    """Counts of the projection's outcomes over a run; :attr:`summary` is a live mapping (the
    owner puts it in the run summary's ``extra.balance.limits``)."""

    def __init__(self) -> None:
        self.summary: dict[str, float | int | None] = {
            "ticks": 0, "inactive": 0, "optimal": 0, "softened": 0, "failed": 0,
            "violation_max": 0.0,  # [N or N.m] largest row violation of a returned command
            "ms_mean": None, "ms_max": None,  # [ms] projection wall time per tick
        }  # fmt: skip
        self._ms_total = 0.0  # [ms]

    def record(self, outcome: LimitsOutcome) -> None:
        s = self.summary
        s["ticks"] = int(s["ticks"] or 0) + 1
        s[outcome.command.status] = int(s[outcome.command.status] or 0) + 1
        s["violation_max"] = max(float(s["violation_max"] or 0.0), outcome.command.violation)
        self._ms_total += outcome.ms
        s["ms_mean"] = self._ms_total / int(s["ticks"])
        s["ms_max"] = outcome.ms if s["ms_max"] is None else max(float(s["ms_max"]), outcome.ms)

