"""QP rows keeping each balanced contact's *predicted* wrench admissible (beyond the thesis: its
"future work" on contact limits).

With the surface's acceleration a = J q̈ + J̇ v held for ``T`` = ``horizon`` (world axes), the
controller's compliance model predicts

    f(T) = f_meas − K_p (v T + a T²/2) − K_d a T        (and the same for the moment, K_tp, K_td)

and the rows ask the surface-frame prediction to lie in the contact's wrench cone
(:func:`fsm_balance.mechanics.wrench_cone`: f_z ≥ ``min_force``, the inscribed friction pyramid,
the CoP in the surface rectangle). A row the measured wrench already violates is relaxed to "no
worse than now", so the QP stays feasible after a push. The solver takes the object through
``add_constraint``: ``name`` and ``rows(model) -> (G, h)`` with G q̈ ≤ h.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from fsm_balance.balance.compliant_law import CompliantLaw
from fsm_balance.config.strict import check, non_negative, positive
from fsm_balance.mechanics import wrench_cone


@dataclass(frozen=True, kw_only=True)
class ConstraintsConfig:
    """Which limits to keep on the predicted wrenches (native backend: PlaCo takes no extra rows)."""

    friction: float | None = field(default=None, metadata=check(positive))  # Coulomb μ
    cop: bool = False
    horizon: float = field(default=0.05, metadata=check(positive))  # [s] prediction horizon
    min_force: float = field(default=0.0, metadata=check(non_negative))  # [N] normal force floor

    @property
    def any(self) -> bool:
        return self.friction is not None or self.cop


class FrameModel(Protocol):
    """What the rows need of a robot model (``RobotModel``)."""

    nv: int

    def frame_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]: ...
    def frame_velocity(self, name: str) -> tuple[np.ndarray, np.ndarray]: ...
    def frame_jacobian(self, name: str) -> np.ndarray: ...
    def frame_jdot_v(self, name: str) -> np.ndarray: ...


MeasuredWrench = Callable[[str], "tuple[np.ndarray, np.ndarray] | None"]  # surface -> (force, torque), surface frame


class PredictedWrenchLimits:
    """G q̈ ≤ h on every contact of ``law``'s reference; see the module docstring."""

    def __init__(self, name: str, law: CompliantLaw, config: ConstraintsConfig, *, measured_wrench: MeasuredWrench,
                 observed: FrameModel, half_extents: dict[str, tuple[float, float]]) -> None:
        self.name = name
        self.law = law
        self.config = config
        self.measured_wrench = measured_wrench
        self.observed = observed  # the observed robot: rotates the measured wrench to world axes
        self.half_extents = half_extents  # [m] surface -> (X, Y)

    def cone(self, surface: str) -> tuple[np.ndarray, np.ndarray]:
        """(G, h) on a surface-frame wrench (force, torque) for ``surface``."""
        c = self.config
        return wrench_cone(friction=c.friction, half_extents=self.half_extents[surface] if c.cop else None,
                           min_force=c.min_force)

    def rows(self, model: FrameModel) -> tuple[np.ndarray, np.ndarray]:
        T = self.config.horizon  # [s]
        feedback = self.law.feedback
        G_all, h_all = [], []
        surfaces = feedback.reference.surfaces if feedback is not None else ()
        for i, s in enumerate(surfaces):
            c = feedback.model.contacts[i]
            w = self.measured_wrench(s)
            if w is None:
                continue
            f, t = np.asarray(w[0], float), np.asarray(w[1], float)
            R = model.frame_pose(s)[0]
            v, om = model.frame_velocity(s)
            Rw = self.observed.frame_pose(s)[0]
            w0 = np.concatenate([Rw @ f - c.Kfp @ v * T, Rw @ t - c.Ktp @ om * T])  # world, at a = 0
            Wa = np.zeros((6, 6))
            Wa[:3, :3] = -(0.5 * T * T * c.Kfp + T * c.Kfd)
            Wa[3:, 3:] = -(0.5 * T * T * c.Ktp + T * c.Ktd)
            Rt = np.zeros((6, 6))
            Rt[:3, :3] = R.T
            Rt[3:, 3:] = R.T
            G, h = self.cone(s)
            GR = G @ Rt
            h = np.maximum(h, G @ np.concatenate([f, t]))  # already violated: ask for "no worse than now"
            J, b = model.frame_jacobian(s), model.frame_jdot_v(s)
            G_all.append(GR @ Wa @ J)
            h_all.append(h - GR @ (w0 + Wa @ b))
        if not G_all:
            return np.zeros((0, model.nv)), np.zeros(0)
        return np.vstack(G_all), np.concatenate(h_all)
