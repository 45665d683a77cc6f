"""The LIPM stabilizer's components without a robot: DCM feedback sign, load split, foot damping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsm_balance.balance import DCMFeedback, FootContact, desired_force, distribute_wrench, force_difference
from fsm_balance.balance.stabilizer_config import DCMTrackingConfig, FDQPWeights, StabilizerAdmittanceConfig
from fsm_balance.mechanics import GRAVITY_ACCELERATION, zmp

MASS = 60.0  # [kg]
HEIGHT = 0.8  # [m] CoM above the soles
DT = 0.005  # [s]


def _feet() -> list[FootContact]:
    return [FootContact(s, np.eye(3), np.array([0.0, y, 0.0]), np.array([-0.03, y, 0.1]), (0.12, 0.05))
            for s, y in (("LeftFoot", 0.1), ("RightFoot", -0.1))]


def test_dcm_feedback_pushes_the_zmp_ahead_of_a_com_running_forward() -> None:
    fb = DCMFeedback(DCMTrackingConfig(), np.array([0.0, 0.0, HEIGHT]), 0.0)
    assert fb.omega == pytest.approx(math.sqrt(GRAVITY_ACCELERATION / HEIGHT))
    com, comd = np.array([0.01, 0.0, HEIGHT]), np.array([0.1, 0.0, 0.0])
    acc = fb.update(com, comd, np.array([0.0, 0.0, 0.0]), dt=DT)
    assert fb.dcm_error[0] < 0.0  # ξ* − ξ: the DCM ran ahead
    assert acc[0] < 0.0 and acc[2] == 0.0  # decelerate, horizontally only
    f = desired_force(MASS, acc)
    assert f[2] == pytest.approx(MASS * GRAVITY_ACCELERATION)
    p = zmp(f, np.cross(com, f), 0.0)
    assert p[0] > com[0]  # the desired ZMP goes ahead of the CoM
    assert fb.update(com, comd, np.zeros(3), dt=DT, enabled=False).tolist() == [0.0, 0.0, 0.0]


def test_dcm_feedback_is_silent_at_the_reference() -> None:
    fb = DCMFeedback(DCMTrackingConfig(), np.array([0.02, -0.01, HEIGHT]), 0.0)
    acc = fb.update(np.array([0.02, -0.01, HEIGHT]), np.zeros(3), np.array([0.02, -0.01, 0.0]), dt=DT)
    np.testing.assert_allclose(acc, 0.0, atol=1e-15)


@pytest.mark.parametrize("y", [0.0, 0.03, -0.06, 0.09])
def test_the_load_split_between_two_feet_follows_the_zmp(y: float) -> None:
    """Vertical forces in the ratio of the ZMP's position between the ankles (lever rule)."""
    com = np.array([0.0, y, HEIGHT])
    f = desired_force(MASS, np.zeros(3))
    m = np.cross(com, f)
    d = distribute_wrench(_feet(), f, m, zmp(f, m, 0.0), friction=0.7, min_pressure=15.0, weights=FDQPWeights())
    assert d.success
    left, right = d.wrenches["LeftFoot"][0][2], d.wrenches["RightFoot"][0][2]
    share = (y + 0.1) / 0.2  # of the left foot
    assert left + right == pytest.approx(MASS * GRAVITY_ACCELERATION, rel=1e-3)
    assert left / (left + right) == pytest.approx(share, abs=0.02)
    np.testing.assert_allclose(zmp(d.net_force, d.net_moment, 0.0)[:2], [0.0, y], atol=2e-3)


def test_force_difference_lowers_the_foot_that_should_carry_more() -> None:
    fd = force_difference(StabilizerAdmittanceConfig(), 0.0, target_fz=(400.0, 200.0), measured_fz=(300.0, 300.0),
                          target_z=(0.0, 0.0), z=(0.0, 0.0))
    assert fd.dfz_error == pytest.approx(200.0)
    assert fd.velocity_a < 0.0 < fd.velocity_b and fd.velocity_a == pytest.approx(-fd.velocity_b)
    vdc = force_difference(StabilizerAdmittanceConfig(dfz=0.0), 1.0, target_fz=(0.0, 0.0), measured_fz=(0.0, 0.0),
                           target_z=(0.0, 0.0), z=(-0.01, -0.01))
    assert vdc.velocity_a == vdc.velocity_b == pytest.approx(0.01)  # both feet back up to their targets
