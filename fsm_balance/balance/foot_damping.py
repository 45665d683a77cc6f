"""mc_rtc's foot force-difference control and vertical drift compensation (two feet).

The difference of the feet's vertical forces tracks the distributed one by moving the feet
vertically in opposite directions (admittance ``dfz`` [m/(s.N)], damping ``dfz_damping`` [1/s]
on their height difference); the vertical drift compensation (``vdc`` [1/s]) brings the sum of
their heights back to the targets'. The result is a feed-forward vertical velocity per foot
(world z), ½ (v_vdc ∓ v_dfz).
"""

from __future__ import annotations

from dataclasses import dataclass

from fsm_balance.balance.stabilizer_config import StabilizerAdmittanceConfig


@dataclass(frozen=True)
class ForceDifference:
    dfz_error: float  # [N] (f_a,z − f_b,z)_target − (f_a,z − f_b,z)_measured, world
    vdc_error: float  # [m] (z_a + z_b)_target − (z_a + z_b)
    velocity_a: float  # [m/s] world z feed-forward of foot a
    velocity_b: float  # [m/s] of foot b


def force_difference(admittance: StabilizerAdmittanceConfig, vdc_frequency: float, *,
                     target_fz: tuple[float, float], measured_fz: tuple[float, float],
                     target_z: tuple[float, float], z: tuple[float, float]) -> ForceDifference:
    """The two feet's vertical feed-forward velocities (see the module docstring): world normal
    forces [N] (target, measured) and sole heights [m] (task target, control robot), feet (a, b)."""
    dfz_error = float((target_fz[0] - target_fz[1]) - (measured_fz[0] - measured_fz[1]))
    height_error = (target_z[0] - target_z[1]) - (z[0] - z[1])
    vdc_error = float((target_z[0] + target_z[1]) - (z[0] + z[1]))
    dz_ctrl = admittance.dfz * dfz_error - admittance.dfz_damping * height_error
    dz_vdc = vdc_frequency * vdc_error
    return ForceDifference(dfz_error, vdc_error, 0.5 * (dz_vdc - dz_ctrl), 0.5 * (dz_vdc + dz_ctrl))
