"""mc_rtc's LIPM DCM feedback and CoM command (``LIPMStabilizerTask``, Murooka et al. 2021).

LIPM with ω = √(g/h), h the CoM height above the soles. From the measured CoM c and velocity ċ,
ξ = c + ċ/ω and the horizontal errors e_c = c* − c, e_ċ = −ċ, e_ξ = e_c + e_ċ/ω. The integral
term is the exponential moving average ē_ξ of e_ξ (time constant ``integrator_time_constant``,
clamped to ``max_average_error``); the derivative term is mc_rtc's stationary-offset filter of
ω (e_ξ − e_zmp) (the DCM error rate estimated from the measured ZMP, its average over
``derivator_time_constant`` removed):

    c̈_d = ω (k_p e_ξ + k_i ē_ξ + k_d ė_ξ) + ω k_ċ e_ċ

The desired wrench is f_d = m (c̈_d − g), no moment about the measured CoM; its ZMP on the sole
plane is the desired ZMP (≈ c − c̈_d/ω²).
"""

from __future__ import annotations

import math

import numpy as np

from fsm_balance.balance.stabilizer_config import DCMTrackingConfig, StabilizerCoMConfig
from fsm_balance.mechanics import GRAVITY, GRAVITY_ACCELERATION


class DCMFeedback:
    """The DCM feedback with its integrator and derivator (see the module docstring)."""

    def __init__(self, config: DCMTrackingConfig, com_target: np.ndarray, sole_height: float) -> None:
        self.config = config
        self.com_target = np.array(com_target, dtype=float)  # c* [m]
        self.sole_height = float(sole_height)  # [m] the ZMP plane
        self.omega = math.sqrt(GRAVITY_ACCELERATION / (self.com_target[2] - self.sole_height))  # [1/s]
        self.dcm_error = np.zeros(3)  # e_ξ [m]
        self.dcm_average = np.zeros(3)  # ē_ξ [m]
        self.deriv_average = np.zeros(3)  # moving average of ω (e_ξ − e_zmp) [m/s]
        self.dcm_velocity_error = np.zeros(3)  # ė_ξ [m/s]

    def dcm(self, com: np.ndarray, com_velocity: np.ndarray) -> np.ndarray:
        """ξ = c + ċ/ω [m]."""
        return com + com_velocity / self.omega

    def update(self, com: np.ndarray, com_velocity: np.ndarray, zmp_measured: np.ndarray, *, dt: float,
               in_the_air: bool = False, enabled: bool = True) -> np.ndarray:
        """c̈_d [m/s^2] now; advances the integrator and the derivator by ``dt`` [s]. In the air
        (no measured ZMP) the derivator resets and the integrator decays."""
        d = self.config
        w = self.omega
        com_error = self.com_target - com
        comd_error = -np.asarray(com_velocity, dtype=float)
        com_error[2] = comd_error[2] = 0.0
        self.dcm_error = com_error + comd_error / w
        if in_the_air:
            self.deriv_average[:] = 0.0
            self.dcm_velocity_error[:] = 0.0
            self.dcm_average += (np.zeros(3) - self.dcm_average) * dt / d.integrator_time_constant
        else:
            zmp_error = np.array([self.com_target[0], self.com_target[1], self.sole_height]) - zmp_measured
            zmp_error[2] = 0.0
            rate = w * (self.dcm_error - zmp_error)
            self.deriv_average += (rate - self.deriv_average) * dt / d.derivator_time_constant
            self.dcm_velocity_error = rate - self.deriv_average
            self.dcm_average += (self.dcm_error - self.dcm_average) * dt / d.integrator_time_constant
        self.dcm_average = np.clip(self.dcm_average, -d.max_average_error, d.max_average_error)
        if not enabled:
            return np.zeros(3)
        return w * (d.prop * self.dcm_error + d.integral * self.dcm_average + d.deriv * self.dcm_velocity_error) + w * d.comd_error * comd_error


def desired_force(mass: float, com_acceleration: np.ndarray) -> np.ndarray:
    """f_d = m (c̈_d − g) [N], world."""
    return mass * (com_acceleration - GRAVITY)


class CoMCommand:
    """The CoM task's target: the reference held (mc_rtc), or with ``feedforward`` a CoM integrated
    from c̈_d (z held), kept within ``max_lead`` of the measured CoM (anti-windup: while a sole
    tips the measured CoM does not follow); with ``saturate`` the commanded acceleration is the
    distributed (feasible) wrench's, ω²(c − ZMP_distributed)."""

    def __init__(self, config: StabilizerCoMConfig, command: np.ndarray, offset: np.ndarray, height: float) -> None:
        self.config = config
        self.position = np.array(command, dtype=float)  # [m] commanded CoM of the control robot
        self.velocity = np.zeros(3)  # [m/s]
        self.acceleration = np.zeros(3)  # [m/s^2]
        self.offset = np.array(offset, dtype=float)  # [m] control − measured CoM at start (servo sag)
        self.height = float(height)  # [m] the reference CoM height (world z)

    def update(self, com: np.ndarray, com_velocity: np.ndarray, com_acc: np.ndarray, zmp_distributed: np.ndarray,
               omega: float, *, dt: float, active: bool) -> None:
        tc = self.config
        if not active:  # the task holds ``position`` at rest (the velocity is kept for a re-enable)
            self.acceleration = np.zeros(3)
            return
        acc = com_acc.copy()
        if tc.saturate:
            acc[:2] = omega ** 2 * (com[:2] - zmp_distributed[:2])
        acc[2] = 0.0
        self.acceleration = acc
        self.velocity = self.velocity + acc * dt
        self.position = self.position + self.velocity * dt
        if tc.max_lead is not None:
            anchor = com + self.offset
            lead = self.position[:2] - anchor[:2]
            clipped = np.clip(lead, -tc.max_lead, tc.max_lead)
            hit = clipped != lead
            self.position[:2] = anchor[:2] + clipped
            self.velocity[:2][hit] = com_velocity[:2][hit]
        self.position[2] = self.height + self.offset[2]
        self.velocity[2] = 0.0
