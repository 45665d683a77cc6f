"""Configuration of the contact compliance estimator (:mod:`fsm_balance.compliance.estimator`).

Two kinds of axes share the estimator's structure but not their units: the three linear axes
(normal and two tangential: deflection [m], rate [m/s], force [N]) and the three angular axes
(two tilts and the yaw: rotation error Θ [rad], angular rate [rad/s], moment [N.m]). Each kind
has its own :class:`AxisConfig`; the forgetting, window and sample counts are shared.
"""

from __future__ import annotations

from dataclasses import dataclass, field


def _require(ok: bool, message: str) -> None:
    if not ok:
        raise ValueError(message)


@dataclass(frozen=True)
class AxisConfig:
    """Bounds, excitation thresholds and priors of one kind of axis (units: linear / angular).

    The excitation thresholds are standard deviations of the regressor over the excitation
    window: they must sit above the noise of the deflection measurement (joint encoders and
    the base estimate), otherwise the estimator fits that noise. The defaults are a few times
    what a humanoid's kinematics resolve at the sole (~0.05 mm, ~0.5 mrad); the rate thresholds
    are the deflection thresholds times 10 rad/s (a 1.6 Hz sway, below the pads' resonances).
    """

    stiffness_min: float  # [N/m | N.m/rad] > 0: the smallest stiffness handed out
    stiffness_max: float  # [N/m | N.m/rad] the largest stiffness handed out
    damping_max: float  # [N.s/m | N.m.s/rad] the largest damping handed out (the smallest is 0)
    deflection_threshold: float  # [m | rad] std of the deflection that excites the stiffness
    rate_threshold: float  # [m/s | rad/s] std of the deflection rate that excites the damping
    noise_std: float  # [N | N.m] prior std of the wrench residual (sensor noise), before any sample
    bias_std: float  # [N | N.m] prior std of the preload term (absorbs the unknown rest pose)

    def __post_init__(self) -> None:
        _require(0.0 < self.stiffness_min < self.stiffness_max,
                 f"need 0 < stiffness_min < stiffness_max, got {self.stiffness_min}, {self.stiffness_max}")
        _require(self.damping_max > 0.0, f"damping_max must be > 0, got {self.damping_max}")
        for name in ("deflection_threshold", "rate_threshold", "noise_std", "bias_std"):
            _require(getattr(self, name) > 0.0, f"{name} must be > 0, got {getattr(self, name)}")


def _linear_default() -> AxisConfig:
    return AxisConfig(stiffness_min=1.0e2, stiffness_max=1.0e7, damping_max=1.0e5, deflection_threshold=2.0e-4,
                      rate_threshold=2.0e-3, noise_std=2.0, bias_std=1.0e3)


def _angular_default() -> AxisConfig:
    return AxisConfig(stiffness_min=1.0, stiffness_max=1.0e6, damping_max=1.0e4, deflection_threshold=2.0e-3,
                      rate_threshold=2.0e-2, noise_std=0.2, bias_std=1.0e2)


@dataclass(frozen=True)
class EstimatorConfig:
    """Recursive least squares with exponential forgetting, gated by excitation.

    Sample counts are per estimator update; the comments give their length at the 200 Hz
    control rate.
    """

    forgetting_factor: float = 0.995  # [-] λ per sample: memory 1/(1-λ) = 200 samples = 1 s
    excitation_window: int = 50  # [samples] window of the excitation test (0.25 s)
    min_samples: int = 40  # [samples] excited updates of a parameter before its estimate is handed out (0.2 s)
    prior_relative_std: float = 1.0  # [-] std of the prior stiffness and damping, relative to their value
    approach_min_force: float = 5.0  # [N] guarded-approach samples below this normal force are not in contact yet
    linear: AxisConfig = field(default_factory=_linear_default)  # normal and tangential axes
    angular: AxisConfig = field(default_factory=_angular_default)  # tilt and yaw axes

    def __post_init__(self) -> None:
        _require(0.0 < self.forgetting_factor <= 1.0, f"forgetting_factor must be in (0, 1], got {self.forgetting_factor}")
        _require(self.excitation_window >= 2, f"excitation_window must be >= 2 samples, got {self.excitation_window}")
        _require(self.min_samples >= 1, f"min_samples must be >= 1, got {self.min_samples}")
        _require(self.prior_relative_std > 0.0, f"prior_relative_std must be > 0, got {self.prior_relative_std}")
        _require(self.approach_min_force >= 0.0, f"approach_min_force must be >= 0, got {self.approach_min_force}")

    def axis(self, index: int) -> AxisConfig:
        """The config of contact axis ``index`` (0-2 linear: x, y tangential, z normal; 3-5 angular)."""
        return self.linear if index < 3 else self.angular
