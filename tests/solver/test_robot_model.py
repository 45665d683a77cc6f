"""RobotModel: finite-difference checks of every jacobian and Jdot·v, the levelled half-sitting, dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from solver_helpers import FD_STEP, along, random_state

from fsm_balance.errors import RobotModuleError, UnknownNameError
from fsm_balance.robot.model import RobotModel

FRAMES = ["LeftFoot", "RightFoot", "LeftHand", "RightHand", "PELVIS_S", "WAIST_R_S", "R_WRIST_Y_S"]


def _frame_state(
    model: RobotModel, q: np.ndarray, v: np.ndarray, frame: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    model.update(q, v)
    R, p = model.frame_pose(frame)
    return R, p, model.frame_jacobian(frame).copy()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_frame_jacobians_and_bias_match_finite_differences(model: RobotModel, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q, v = random_state(model, rng)
    h = FD_STEP
    for frame in FRAMES:
        model.update(q, v)
        J, bias = model.frame_jacobian(frame).copy(), model.frame_jdot_v(frame).copy()
        vel = np.concatenate(model.frame_velocity(frame))
        Rp, pp, Jp = _frame_state(model, along(model, q, v, h), v, frame)
        Rm, pm, Jm = _frame_state(model, along(model, q, v, -h), v, frame)
        twist_fd = np.concatenate([(pp - pm) / (2 * h), pin.log3(Rp @ Rm.T) / (2 * h)])
        np.testing.assert_allclose(J @ v, twist_fd, atol=1e-6, err_msg=frame)
        np.testing.assert_allclose(vel, J @ v, atol=1e-12, err_msg=frame)
        np.testing.assert_allclose(bias, (Jp - Jm) @ v / (2 * h), atol=1e-5, err_msg=frame)


@pytest.mark.parametrize("seed", [3, 4])
def test_com_jacobian_and_bias_match_finite_differences(model: RobotModel, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q, v = random_state(model, rng)
    h = FD_STEP
    model.update(q, v)
    J, bias, vel = model.com_jacobian().copy(), model.com_jdot_v(), model.com_velocity()
    model.update(along(model, q, v, h), v)
    cp, Jp = model.com(), model.com_jacobian().copy()
    model.update(along(model, q, v, -h), v)
    cm, Jm = model.com(), model.com_jacobian().copy()
    np.testing.assert_allclose(J @ v, (cp - cm) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(vel, J @ v, atol=1e-12)
    np.testing.assert_allclose(bias, (Jp - Jm) @ v / (2 * h), atol=1e-6)


def test_half_sitting_levels_the_soles_and_centres_the_feet(model: RobotModel) -> None:
    module = model.module
    q = model.half_sitting_q()
    model.update(q, np.zeros(model.nv))
    np.testing.assert_allclose(q[3:7], [0, 0, 0, 1], atol=1e-15)  # base upright
    heights = []
    for sole in module.config.level_soles:
        R, p = model.frame_pose(sole)
        np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=1e-10)  # flat
        heights.append(p[2])
    assert min(heights) == pytest.approx(0.0, abs=1e-12)
    assert max(heights) < 2e-4  # the stance's hip rolls leave the other sole 0.1 mm higher
    mid = np.mean([model.frame_pose(f)[1][:2] for f in module.config.feet], axis=0)
    np.testing.assert_allclose(mid, 0.0, atol=1e-12)
    for joint, value in module.half_sitting.items():
        if joint in model.joint_names:
            change = abs(q[model.q_index(joint)] - value)
            assert change < (0.025 if "ANKLE" in joint else 1e-15), joint


def test_configuration_from_round_trip(model: RobotModel) -> None:
    R = pin.rpy.rpyToMatrix(0.1, -0.2, 0.3)
    q = model.configuration_from({"WAIST_P": 0.3, "R_UTHUMB": 0.5}, (R, np.array([0.1, 0.2, 0.8])))
    assert q[model.q_index("WAIST_P")] == 0.3  # locked R_UTHUMB ignored
    np.testing.assert_allclose(pin.Quaternion(q[3:7]).matrix(), R, atol=1e-12)
    assert q[model.q_index("L_KNEE")] == model.half_sitting_q()[model.q_index("L_KNEE")]
    with pytest.raises(UnknownNameError):
        model.configuration_from({"KNEE": 0.1})
    assert model.half_sitting_posture()["WAIST_P"] == model.half_sitting_q()[model.q_index("WAIST_P")]


def test_limits_in_qp_joint_order(model: RobotModel) -> None:
    assert model.joint_names == [str(n) for n in list(model.model.names)[2:]]
    assert len(model.joint_names) == model.nv - 6 == 32
    for i, name in enumerate(model.joint_names):
        j = model.module.joints[name]
        assert (model.lower_position_limit[i], model.upper_position_limit[i]) == (j.lower, j.upper)
        assert (model.velocity_limit[i], model.effort_limit[i]) == (j.velocity, j.effort)
    assert np.all(model.lower_position_limit < model.upper_position_limit)
    assert model.mass == pytest.approx(62.4)
    with pytest.raises(UnknownNameError):
        model.frame_id("LeftFot")
    with pytest.raises(RobotModuleError):
        model.update(np.zeros(3), np.zeros(3))


def test_dynamics_terms(model: RobotModel) -> None:
    rng = np.random.default_rng(5)
    q, v = random_state(model, rng)
    model.update(q, v)
    M, h, C = model.mass_matrix(), model.nonlinear_effects(), model.coriolis_matrix()
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    bare = RobotModel(model.module, armature=False)
    bare.update(q, v)
    np.testing.assert_allclose(
        M - bare.mass_matrix(), np.diag(np.r_[np.zeros(6), np.full(model.n_joints, model.armature)]), atol=1e-12
    )
    g = pin.computeGeneralizedGravity(model.model, model.model.createData(), q)
    np.testing.assert_allclose(h, C @ v + g, atol=1e-9)
    # passivity: Ṁ − 2C is skew-symmetric
    dt = 1e-6
    model.update(along(model, q, v, dt), v)
    Mp = model.mass_matrix().copy()
    model.update(along(model, q, v, -dt), v)
    Mdot = (Mp - model.mass_matrix()) / (2 * dt)
    S = Mdot - 2 * C
    np.testing.assert_allclose(S, -S.T, atol=1e-5)
