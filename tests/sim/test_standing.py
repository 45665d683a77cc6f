"""Servos-only standing on a rigid floor and on pads; the wrench convention against MuJoCo's contact forces."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from simhelpers import PAD_GAINS, pads_env, rigid_env

from fsm_balance.sim.config import EnvironmentConfig, ObjectConfig, PadConfig
from fsm_balance.sim.simulator import Simulator

FEET = ("LeftFoot", "RightFoot")


def contact_force_sum(sim: Simulator, surface: str) -> np.ndarray:
    """Independent oracle: sum of mj_contactForce on the surface's geom, env-on-robot, surface frame, about its origin."""
    m, d = sim.model, sim.data
    geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{surface}_geom")
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, surface)
    o, R = d.site_xpos[site], d.site_xmat[site].reshape(3, 3)
    f, t, f6 = np.zeros(3), np.zeros(3), np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if geom not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        fw = c.frame.reshape(3, 3).T @ f6[:3]  # on geom2, world frame
        fw = fw if c.geom2 == geom else -fw
        f += fw
        t += np.cross(c.pos - o, fw)
    return np.concatenate([R.T @ f, R.T @ t])


@pytest.mark.parametrize("env", [rigid_env(), pads_env()], ids=["rigid", "pads"])
def test_servos_only_stand_3s(module, pinrobot, q_stance, sim_cfg, env) -> None:
    sim = Simulator(module, sim_cfg, env, [], q_stance)
    weight = pinrobot.mass * 9.81
    sums = []
    for k in range(300):  # 3 s at 10 ms ticks
        sim.step(10)
        s = sim.observe()
        assert not s.fell and not s.diverged, s.status
        if k >= 200:
            sums.append(sum(s.wrenches[f].force[2] for f in FEET))
            for f in FEET:
                force, torque = s.wrenches[f]
                np.testing.assert_allclose(s.wrenches[f].vector(), contact_force_sum(sim, f), atol=1e-6 * weight)
                np.testing.assert_allclose(s.wrenches[f].vector(), sim.contact_wrench(f).vector(), atol=1e-6 * weight)
                assert force[2] > 0.3 * weight  # both feet carry load, force_z > 0 (env pushes the robot up)
                assert abs(-torque[1] / force[2]) < 0.1 and abs(torque[0] / force[2]) < 0.05  # CoP within the sole
    assert s.contact_flags["LeftFoot"] and s.contact_flags["RightFoot"]
    assert not s.contact_flags["LeftHand"] and not s.contact_flags["RightHand"]
    assert np.mean(sums) == pytest.approx(weight, rel=0.02)
    assert np.max(np.abs(np.array(sums) - weight)) < 0.05 * weight
    assert s.q[2] > q_stance[2] - 0.03
    if sim.info.pads:
        for pad in s.pads.values():  # each pad carries about half the weight: deflection ~ (m g / 2) / K
            assert pad.displacement[2] == pytest.approx(-weight / 2 / 2e4, rel=0.1)


def test_wrench_during_motion_matches_contacts(module, q_stance, sim_cfg) -> None:
    """Swaying servo references: the inertia compensation keeps the sensor wrench on the contact sum."""
    sim = Simulator(module, sim_cfg, rigid_env(), [], q_stance)
    sim.step(300)
    jm = sim.joint_map()
    for k in range(100):
        q_ref = q_stance.copy()
        phase = 2 * np.pi * 2.0 * k * 0.005
        for name in ("L_HIP_R", "R_HIP_R"):
            q_ref[jm[name]["q"]] += 0.05 * np.sin(phase)
        for name in ("L_ANKLE_R", "R_ANKLE_R"):
            q_ref[jm[name]["q"]] -= 0.05 * np.sin(phase)
        sim.set_joint_targets(q_ref)
        sim.step(5)
        s = sim.observe()
        for f in FEET:
            np.testing.assert_allclose(s.wrenches[f].vector(), contact_force_sum(sim, f), atol=1e-6 * 600)
    assert not s.fell


def test_palm_on_a_padded_box(module, pinrobot, q_stance, sim_cfg) -> None:
    """The palm box sits inside the hand (its surface z points out of the palm): a box under it pushes it up."""
    palm = pinrobot.frame_pose(q_stance, "RightHand")
    top = palm.translation + np.array([0.0, 0.0, 0.005])  # 5 mm into the palm: the box carries some load
    size = (0.2, 0.2, float(top[2]))
    obj = ObjectConfig(size=size, position=(top[0], top[1], top[2] / 2), pad=PadConfig(**PAD_GAINS))
    sim = Simulator(module, sim_cfg, EnvironmentConfig(objects={"Box": obj}), [], q_stance)
    sim.step(1000)
    s = sim.observe()
    assert s.contact_flags["RightHand"] and not s.contact_flags["LeftHand"]
    R_palm = sim.data.site_xmat[sim.info.surface_sites["RightHand"]].reshape(3, 3)
    force_world = R_palm @ s.wrenches["RightHand"].force
    assert force_world[2] > 5.0  # the environment pushes the hand up
    np.testing.assert_allclose(s.wrenches["RightHand"].vector(), contact_force_sum(sim, "RightHand"), atol=1e-6)
    assert s.pads["BoxPad"].displacement[2] < 0.0
