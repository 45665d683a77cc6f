"""Joint position and velocity limits: the velocity damper as bounds on the joints' q̈.

With d_lo = q − q_min, d_up = q_max − q, q_i = interval·range, q_s = security·range
(eq. 3.13–3.14)::

    lb dt = max(q̇_min, −ζ (d_lo − q_s)/(q_i − q_s)) − q̇      (eq. 3.11, the damper term's sign
    ub dt = min(q̇_max,  ζ (d_up − q_s)/(q_i − q_s)) − q̇       restored: it bounds the velocity
                                                               towards the limit)

so the velocity towards a limit shrinks linearly to zero at the safety distance. Joints without
a finite range keep only their velocity limit; disabled limits leave the ±``bound`` box.
"""

from __future__ import annotations

import numpy as np

from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.config import JointLimitsConfig
from fsm_balance.solver.limits.limit import Bounds


class JointLimits:
    """Velocity-damper bounds on the joints' q̈ [rad/s^2] (eq. 3.11–3.14, see the module docstring).

    ``dt`` [s] is the control period (the damper's horizon), ``bound`` [rad/s^2] the box every
    bound is clipped to (the solver's ``base_bound``).
    """

    def __init__(self, model: RobotModel, config: JointLimitsConfig, dt: float, bound: float) -> None:
        self.config = config
        self.dt = dt
        self.bound = bound
        nj = model.n_joints
        rng = model.upper_position_limit - model.lower_position_limit
        self._limited = np.isfinite(rng) & (rng > 0.0)
        rng = np.where(self._limited, rng, 1.0)
        self._q_i = config.interval * rng
        self._q_s = config.security * rng
        vel = config.velocity_scale * model.velocity_limit  # [rad/s]
        self._v_max = np.where(np.isfinite(vel), vel, bound)
        self._v_min = -self._v_max
        self._scale = config.damper / (self._q_i - self._q_s)  # ζ / (q_i − q_s) [1/s]
        self._all_limited = bool(np.all(self._limited))
        self._jq = slice(7, 7 + nj)
        self._jv = slice(6, 6 + nj)

    def bounds(self, model: RobotModel) -> Bounds:
        """(lb, ub) on the joints' q̈ at the model's state [rad/s^2]."""
        bound, dt = self.bound, self.dt
        if not self.config.enabled:
            return Bounds(np.full(model.n_joints, -bound), np.full(model.n_joints, bound))
        q, qd = model.q[self._jq], model.v[self._jv]
        scale = self._scale
        damp_lo = -scale * ((q - model.lower_position_limit) - self._q_s)
        damp_hi = scale * ((model.upper_position_limit - q) - self._q_s)
        v_lo = np.maximum(self._v_min, damp_lo)  # [rad/s]
        v_hi = np.minimum(self._v_max, damp_hi)
        if not self._all_limited:  # unlimited joints: the velocity limit alone
            v_lo = np.where(self._limited, v_lo, self._v_min)
            v_hi = np.where(self._limited, v_hi, self._v_max)
        v_hi = np.maximum(v_hi, v_lo)  # beyond both safety margins (tiny ranges): keep the set non-empty
        # np.clip as maximum then minimum (the same values without np.clip's wrapper)
        return Bounds(np.minimum(np.maximum((v_lo - qd) / dt, -bound), bound),
                      np.minimum(np.maximum((v_hi - qd) / dt, -bound), bound))
