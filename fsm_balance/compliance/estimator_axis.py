"""One axis of a contact: stiffness, damping and preload by gated recursive least squares.

Model of the axis (SPEC §2, one diagonal entry of the contact-frame K and D):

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
After each update θ is projected on the physical box k ∈ [k_min, k_max], d ∈ [0, d_max].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsm_balance.compliance.estimator_config import AxisConfig
from fsm_balance.compliance.so3 import Array

K, D, C = 0, 1, 2  # parameter indices in θ
_SUBSETS = {"kdc": np.array([K, D, C]), "kc": np.array([K, C]), "dc": np.array([D, C])}


@dataclass(frozen=True)
class ParameterEstimate:
    """One estimated parameter: the value handed out, its confidence, how much data it rests on."""

    value: float  # [SI] the estimate once ready, the prior before
    std: float  # [SI] standard deviation of the value (σ √P_jj once ready, the prior's std before)
    updates: int  # excited samples that updated it
    ready: bool  # updates >= the config's min_samples


class _ExcitationWindow:
    """Exponentially weighted covariance of (x, ẋ) over ~``samples`` samples, shifted by the first sample."""

    def __init__(self, samples: int) -> None:
        self.decay = 1.0 - 1.0 / samples
        self.origin: Array | None = None
        self.weight = 0.0
        self.sum = np.zeros(2)
        self.sum_sq = np.zeros((2, 2))

    def add(self, z: Array) -> None:
        if self.origin is None:
            self.origin = z.copy()
        z = z - self.origin
        self.weight = self.decay * self.weight + 1.0
        self.sum = self.decay * self.sum + z
        self.sum_sq = self.decay * self.sum_sq + np.outer(z, z)

    def covariance(self) -> Array:
        if self.weight < 2.0:
            return np.zeros((2, 2))
        mean = self.sum / self.weight
        return self.sum_sq / self.weight - np.outer(mean, mean)


class AxisEstimator:
    """Stiffness k, damping d and preload c of one contact axis (see the module docstring)."""

    def __init__(self, config: AxisConfig, forgetting_factor: float, excitation_window: int, min_samples: int,
                 stiffness: float, damping: float, stiffness_std: float, damping_std: float) -> None:
        self.config = config
        self.forgetting = forgetting_factor
        self.min_samples = min_samples
        self.theta = np.array([float(np.clip(stiffness, config.stiffness_min, config.stiffness_max)),
                               float(np.clip(damping, 0.0, config.damping_max)), 0.0])
        self.prior = self.theta[:2].copy()
        self.prior_std = np.array([float(stiffness_std), float(damping_std)])
        self.noise_var = config.noise_std**2  # [N² | (N.m)²] σ²
        self.P = np.diag([stiffness_std**2, damping_std**2, config.bias_std**2]) / self.noise_var
        self.window = _ExcitationWindow(excitation_window)
        self.updates = np.zeros(2, dtype=int)  # per k, d
        self.rest_samples = 0  # finite samples that excited nothing
        self.rejected = 0  # non-finite samples skipped
        self._started = False

    def set_stiffness(self, value: float, std: float) -> None:
        """Replace the stiffness prior (e.g. the guarded approach's slope) and its std."""
        self.theta[K] = float(np.clip(value, self.config.stiffness_min, self.config.stiffness_max))
        self.prior[K] = self.theta[K]
        self.prior_std[K] = float(std)
        self.P[K, :] = 0.0
        self.P[:, K] = 0.0
        self.P[K, K] = std**2 / self.noise_var

    def excited(self) -> str | None:
        """The parameter subset the current window excites ("kdc", "kc", "dc") or None."""
        cov = self.window.covariance()
        var_x, var_v, cov_xv = cov[0, 0], cov[1, 1], cov[0, 1]
        thr_x, thr_v = self.config.deflection_threshold**2, self.config.rate_threshold**2
        if var_x > thr_x and var_v > thr_v:
            if var_x - cov_xv**2 / var_v > thr_x and var_v - cov_xv**2 / var_x > thr_v:
                return "kdc"
        if var_x > thr_x:
            return "kc"
        if var_v > thr_v:
            return "dc"
        return None

    def update(self, deflection: float, rate: float, wrench: float) -> str | None:
        """One sample: x [m | rad], ẋ [m/s | rad/s], y [N | N.m] on the environment. Returns the updated subset."""
        x, xd, y = float(deflection), float(rate), float(wrench)
        if not (np.isfinite(x) and np.isfinite(xd) and np.isfinite(y)):
            self.rejected += 1
            return None
        phi = np.array([x, xd, 1.0])
        if not self._started:  # the preload from the first sample and the prior k, d
            self.theta[C] = y - self.theta[K] * x - self.theta[D] * xd
            self._started = True
        self.window.add(phi[:2])
        subset = self.excited()
        if subset is None:
            self.rest_samples += 1
            return None
        self._rls_step(_SUBSETS[subset], phi, y)
        for j in (K, D):
            if j in _SUBSETS[subset]:
                self.updates[j] += 1
        return subset

    def _rls_step(self, a: Array, phi: Array, y: float) -> None:
        forget = np.ones(3)
        forget[a] = 1.0 / np.sqrt(self.forgetting)
        P = self.P * np.outer(forget, forget)  # forgetting on the updated parameters only
        residual = y - float(phi @ self.theta)
        Pphi = P @ phi
        innovation = 1.0 + float(phi @ Pphi)  # [-] innovation variance / σ², the held parameters' uncertainty included
        self.noise_var = self.forgetting * self.noise_var + (1.0 - self.forgetting) * residual**2 / innovation
        gain = np.zeros(3)
        gain[a] = Pphi[a] / innovation
        self.theta += gain * residual
        IKH = np.eye(3) - np.outer(gain, phi)
        P = IKH @ P @ IKH.T + np.outer(gain, gain)  # Joseph form: valid with the held rows of the gain at 0
        self.P = 0.5 * (P + P.T)
        self.theta[K] = np.clip(self.theta[K], self.config.stiffness_min, self.config.stiffness_max)
        self.theta[D] = np.clip(self.theta[D], 0.0, self.config.damping_max)

    def _parameter(self, j: int) -> ParameterEstimate:
        if self.updates[j] < self.min_samples:
            return ParameterEstimate(float(self.prior[j]), float(self.prior_std[j]), int(self.updates[j]), False)
        std = float(np.sqrt(max(self.P[j, j], 0.0) * self.noise_var))
        return ParameterEstimate(float(self.theta[j]), std, int(self.updates[j]), True)

    @property
    def stiffness(self) -> ParameterEstimate:
        return self._parameter(K)

    @property
    def damping(self) -> ParameterEstimate:
        return self._parameter(D)

    @property
    def preload(self) -> float:
        """c [N | N.m]: the wrench on the environment at zero deflection and rate."""
        return float(self.theta[C])
