"""A first normal stiffness from the guarded approach (AddContact), before the balance takes the contact.

While AddContact moves a surface onto the environment and waits for the force threshold, the
normal force grows with the penetration. Once in contact (force above
``EstimatorConfig.approach_min_force``), least squares of

    f_n = k p + c

over the samples gives the slope k [N/m] and its standard deviation
``s / (Σ (p − p̄)²)^½`` with ``s² = Σ r² / (n − 2)`` the residual variance. The unknown touch
point and the damping force of an approach at constant speed (d ṗ) go into the intercept c;
a decelerating approach leaves a damping term in the residual, which widens the std.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from fsm_balance.compliance.estimator_axis import ParameterEstimate
from fsm_balance.compliance.estimator_config import EstimatorConfig

_MIN_FIT_SAMPLES = 3  # a line and a residual variance need at least three points


def first_estimate_from_approach(penetration: ArrayLike, force: ArrayLike,
                                 config: EstimatorConfig | None = None) -> ParameterEstimate | None:
    """The normal stiffness from the approach's samples: penetration [m] along the contact normal
    (into the environment, any origin) and normal force [N] (positive when pressing).

    Returns None when the samples in contact do not identify a slope: fewer than three, or a
    penetration range whose std is below the linear deflection threshold. The value is clipped to
    [stiffness_min, stiffness_max]; it is ``ready`` once ``min_samples`` samples were in contact.
    """
    config = config or EstimatorConfig()
    p = np.asarray(penetration, float).ravel()
    f = np.asarray(force, float).ravel()
    if p.shape != f.shape:
        raise ValueError(f"penetration and force must have the same length, got {p.shape} and {f.shape}")
    keep = np.isfinite(p) & np.isfinite(f) & (f >= config.approach_min_force)
    p, f = p[keep], f[keep]
    n = p.size
    if n < _MIN_FIT_SAMPLES or np.std(p) < config.linear.deflection_threshold:
        return None
    dp = p - p.mean()
    spread = float(dp @ dp)  # [m²]
    slope = float(dp @ (f - f.mean())) / spread
    residual = f - f.mean() - slope * dp
    sigma = float(np.sqrt(residual @ residual / (n - 2)))  # [N]
    value = float(np.clip(slope, config.linear.stiffness_min, config.linear.stiffness_max))
    return ParameterEstimate(value, sigma / np.sqrt(spread), n, n >= config.min_samples)
