"""Contact axes: stiffness, damping and preload per axis by gated recursive least squares.

Model of each axis (SPEC §2, one diagonal entry of the contact-frame K and D):

    y = k x + d ẋ + c + e,    φ = (x, ẋ, 1),  θ = (k, d, c)

y is the wrench the robot exerts on the environment along the axis [N | N.m] (minus the
environment's wrench on the robot), x the deflection against a fixed reference pose [m | rad],
ẋ its rate, and c absorbs the preload and the unknown offset between that reference and the
rest pose (c = -k x_rest). e is the sensor noise plus the model error, variance σ².

Recursive least squares with exponential forgetting (λ per sample), as a Schmidt ("consider")
Kalman update: on the subset a of the parameters the motion excites, the others held (their
gain rows 0) but their uncertainty considered:

    P⁻ = S P S,  S = diag(λ^-½ on a, 1 elsewhere)              (forget only what is re-measured)
    ε = y − φᵀθ,   g_a = (P⁻ φ)_a / (1 + φᵀ P⁻ φ),   g_held = 0,   θ ← θ + g ε
    P = (I − g φᵀ) P⁻ (I − g φᵀ)ᵀ + g gᵀ                        (Joseph form, exact for any gain)

With every parameter excited this is the textbook RLS with forgetting. P is scaled so that
cov(θ) = σ² P; σ² is tracked from the normalised innovations ε² / (1 + φᵀP⁻φ), so the
confidence std_j = σ (P_jj)^½ reflects noise and model error. Considering the held parameters
matters: the preload and the stiffness are strongly correlated (c ≈ −k x̄ when the mean
deflection x̄ is far from 0), and a (d, c) update that took k as exact would pin c to the
wrong k.

Excitation test: over an exponentially weighted window, the regressor covariance C of (x, ẋ).
The information on k with d also unknown is the conditional variance C_xx − C_xẋ² / C_ẋẋ (the
Schur complement: the information matrix along that parameter); likewise for d. Both above
their thresholds: (k, d, c) update. Otherwise (k, c) if std(x) is above its threshold, else
(d, c) if std(ẋ) is, else nothing moves (at rest, P and σ² are kept: no covariance wind-up).
The estimate handed out is θ clipped to the physical box k ∈ [k_min, k_max], d ∈ [0, d_max]; the
filter's own θ is not, so that a transient excursion (a noisy first sample, a wrong held
value) stays consistent with P and is corrected by the next samples. Clipping θ inside the
filter instead leaves it inconsistent with P, and with noise the filter can then diverge.

The axes are independent; :class:`AxesEstimator` runs n of them as arrays (one contact: n = 6),
so one sample costs a few dozen small numpy operations whatever n. An axis whose subset is
empty is left bit-for-bit unchanged (zero gain, no forgetting).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fsm_balance.compliance.estimator_config import AxisConfig
from fsm_balance.compliance.so3 import Array

K, D, C = 0, 1, 2  # parameter indices in θ
BoolArray = NDArray[np.bool_]
_TINY = 1e-300  # guards the Schur complements against 0 / 0


@dataclass(frozen=True)
class ParameterEstimate:
    """One estimated parameter: the value handed out, its confidence, how much data it rests on."""

    value: float  # [SI] the estimate (clipped to the config's bounds) once ready, the prior before
    std: float  # [SI] standard deviation of the value (σ √P_jj once ready, the prior's std before)
    updates: int  # excited samples that updated it
    ready: bool  # updates >= the config's min_samples


class _ExcitationWindow:
    """Exponentially weighted covariance of (x, ẋ) per axis over ~``samples`` samples.

    The sums are taken about the first sample, so a large constant deflection does not cancel
    the small variance out of float64.
    """

    def __init__(self, n: int, samples: int) -> None:
        self.samples = samples
        self.decay = 1.0 - 1.0 / samples
        self.origin: Array | None = None
        self.weight = 0.0
        self.sums = np.zeros((n, 5))  # Σ x, Σ ẋ, Σ x², Σ ẋ², Σ x ẋ (weighted)

    def add(self, x: Array, xd: Array) -> None:
        if self.origin is None:
            self.origin = np.stack([x, xd], axis=1)
        u, v = x - self.origin[:, 0], xd - self.origin[:, 1]
        self.weight = self.decay * self.weight + 1.0
        self.sums = self.decay * self.sums + np.stack([u, v, u * u, v * v, u * v], axis=1)

    def moments(self) -> tuple[Array, Array, Array]:
        """(var x, var ẋ, cov(x, ẋ)) per axis; zeros before two samples."""
        if self.weight < 2.0:
            z = np.zeros(self.sums.shape[0])
            return z, z, z
        m = self.sums / self.weight
        return m[:, 2] - m[:, 0] ** 2, m[:, 3] - m[:, 1] ** 2, m[:, 4] - m[:, 0] * m[:, 1]


class AxesEstimator:
    """Stiffness k, damping d and preload c of n independent contact axes (the module docstring)."""

    def __init__(self, configs: Sequence[AxisConfig], forgetting_factor: float, excitation_window: int, min_samples: int,
                 stiffness: ArrayLike, damping: ArrayLike, stiffness_std: ArrayLike, damping_std: ArrayLike) -> None:
        n = len(configs)
        self.forgetting = forgetting_factor
        self.min_samples = min_samples
        self.k_min = np.array([c.stiffness_min for c in configs])  # [N/m | N.m/rad]
        self.k_max = np.array([c.stiffness_max for c in configs])
        self.d_max = np.array([c.damping_max for c in configs])  # [N.s/m | N.m.s/rad]
        self.thr_x2 = np.array([c.deflection_threshold for c in configs]) ** 2  # [m² | rad²]
        self.thr_v2 = np.array([c.rate_threshold for c in configs]) ** 2  # [(m/s)² | (rad/s)²]
        self.theta = np.zeros((n, 3))
        self.theta[:, K] = np.clip(np.broadcast_to(np.asarray(stiffness, float), n), self.k_min, self.k_max)
        self.theta[:, D] = np.clip(np.broadcast_to(np.asarray(damping, float), n), 0.0, self.d_max)
        self.prior = self.theta[:, :2].copy()
        self.prior_std = np.stack([np.broadcast_to(np.asarray(stiffness_std, float), n),
                                   np.broadcast_to(np.asarray(damping_std, float), n)], axis=1).copy()
        self.noise_var = np.array([c.noise_std for c in configs]) ** 2  # [N² | (N.m)²] σ² per axis
        self.bias_var = np.array([c.bias_std for c in configs]) ** 2  # [N² | (N.m)²]
        prior_var = np.stack([self.prior_std[:, 0] ** 2, self.prior_std[:, 1] ** 2, self.bias_var], axis=1)
        self.P = np.einsum("ij,jk->ijk", prior_var / self.noise_var[:, None], np.eye(3))  # (n, 3, 3), cov(θ) = σ² P
        self.window = _ExcitationWindow(n, excitation_window)
        self.updates = np.zeros((n, 2), dtype=int)  # excited updates of k, d per axis
        self.rest_samples = np.zeros(n, dtype=int)  # finite samples that excited nothing, per axis
        self.rejected = 0  # samples with a non-finite entry, skipped
        self._started = False

    def set_stiffness(self, axis: int, value: float, std: float) -> None:
        """Replace axis ``axis``'s stiffness prior (e.g. the guarded approach's slope) and its std."""
        self.theta[axis, K] = self.prior[axis, K] = float(np.clip(value, self.k_min[axis], self.k_max[axis]))
        self.prior_std[axis, K] = float(std)
        self.P[axis, K, :] = self.P[axis, :, K] = 0.0
        self.P[axis, K, K] = std**2 / self.noise_var[axis]

    def restart_contact(self) -> None:
        """The surface touched again (after slipping or rolling on an edge): its rest pose against
        the reference changed. The preload is re-initialised from the next sample with its prior
        std and no correlation; k, d, their covariance and σ² are kept; the window starts afresh."""
        self._started = False
        self.window = _ExcitationWindow(self.theta.shape[0], self.window.samples)
        self.P[:, C, :] = 0.0
        self.P[:, :, C] = 0.0
        self.P[:, C, C] = self.bias_var / self.noise_var

    def excited(self) -> BoolArray:
        """(n, 3) bool: the parameters the current window excites, per axis (k, d, c)."""
        var_x, var_v, cov = self.window.moments()
        x_on, v_on = var_x > self.thr_x2, var_v > self.thr_v2
        both = (x_on & v_on & (var_x - cov**2 / np.maximum(var_v, _TINY) > self.thr_x2)
                & (var_v - cov**2 / np.maximum(var_x, _TINY) > self.thr_v2))
        k_only = ~both & x_on
        d_only = ~both & ~x_on & v_on
        return np.stack([both | k_only, both | d_only, both | k_only | d_only], axis=1)

    def update(self, deflection: ArrayLike, rate: ArrayLike, wrench: ArrayLike) -> BoolArray:
        """One sample per axis: x [m | rad], ẋ [m/s | rad/s], y [N | N.m] on the environment.

        Returns the (n, 3) mask of the parameters it updated (all False for a skipped sample).
        """
        x, xd, y = (np.asarray(a, float) for a in (deflection, rate, wrench))
        n = self.theta.shape[0]
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(xd)) and np.all(np.isfinite(y))):
            self.rejected += 1
            return np.zeros((n, 3), dtype=bool)
        phi = np.stack([x, xd, np.ones(n)], axis=1)
        if not self._started:  # the preload from the first sample and the prior k, d
            self.theta[:, C] = y - self.theta[:, K] * x - self.theta[:, D] * xd
            self._started = True
        self.window.add(x, xd)
        mask = self.excited()
        moving = mask[:, C]
        self.rest_samples += ~moving
        if moving.any():
            self._step(mask, phi, y)
            self.updates += mask[:, :2]
        return mask

    def _step(self, mask: BoolArray, phi: Array, y: Array) -> None:
        forget = np.where(mask, 1.0 / np.sqrt(self.forgetting), 1.0)
        P = self.P * forget[:, :, None] * forget[:, None, :]  # forgetting on the updated parameters only
        residual = y - np.einsum("ij,ij->i", phi, self.theta)
        Pphi = np.einsum("ijk,ik->ij", P, phi)
        innovation = 1.0 + np.einsum("ij,ij->i", phi, Pphi)  # [-] innovation variance / σ², held parameters included
        moving = mask[:, C]
        lam = self.forgetting
        self.noise_var = np.where(moving, lam * self.noise_var + (1.0 - lam) * residual**2 / innovation, self.noise_var)
        gain = np.where(mask, Pphi / innovation[:, None], 0.0)
        self.theta += gain * residual[:, None]
        IKH = np.eye(3) - gain[:, :, None] * phi[:, None, :]
        P = IKH @ P @ IKH.transpose(0, 2, 1) + gain[:, :, None] * gain[:, None, :]  # Joseph form: exact for any gain
        self.P = 0.5 * (P + P.transpose(0, 2, 1))

    def parameter(self, axis: int, j: int) -> ParameterEstimate:
        """Parameter ``j`` (K or D) of axis ``axis``: the estimate once ready, the prior before."""
        updates = int(self.updates[axis, j])
        if updates < self.min_samples:
            return ParameterEstimate(float(self.prior[axis, j]), float(self.prior_std[axis, j]), updates, False)
        lo, hi = (self.k_min[axis], self.k_max[axis]) if j == K else (0.0, self.d_max[axis])
        std = float(np.sqrt(max(self.P[axis, j, j], 0.0) * self.noise_var[axis]))
        return ParameterEstimate(float(np.clip(self.theta[axis, j], lo, hi)), std, updates, True)

    def stiffness(self, axis: int) -> ParameterEstimate:
        return self.parameter(axis, K)

    def damping(self, axis: int) -> ParameterEstimate:
        return self.parameter(axis, D)

    def preload(self, axis: int) -> float:
        """c [N | N.m]: the wrench on the environment at zero deflection and rate."""
        return float(self.theta[axis, C])
