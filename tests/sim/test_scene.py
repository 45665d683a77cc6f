"""Scene building and the pinocchio <-> MuJoCo conventions (real MuJoCo, pinocchio FK as the oracle)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from simhelpers import pads_env, rigid_env, table_env

from fsm_balance.sim.config import environment_surfaces
from fsm_balance.sim.scene import ENV_CONAFFINITY, ENV_CONTYPE, build_scene
from fsm_balance.sim.simulator import Simulator


@pytest.mark.parametrize("env", [rigid_env(), pads_env(), table_env()], ids=["rigid", "pads", "table"])
def test_scene_builds_with_pinocchio_mass(module, pinrobot, q_stance, sim_cfg, env) -> None:
    model, info = build_scene(module, sim_cfg, env, q_stance)
    assert pinrobot.mass == pytest.approx(62.4, rel=1e-9)
    assert model.body_subtreemass[info.root_body_id] == pytest.approx(pinrobot.mass, rel=1e-6)
    assert info.root_body == "base_link"
    for body in ("base_link", "PELVIS_S", "WAIST_R_S", "L_ANKLE_P_S", "rfsensor"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) >= 0
    # only non-mimic joints are actuated: 32 QP joints + the two thumbs (held at their reference)
    assert model.nu == len(info.layout.joint_names) + 2 == 34
    assert info.held_joints == ["R_UTHUMB", "L_UTHUMB"]
    # robot geoms never collide with each other, environment geoms never with each other
    robot = set(info.surface_geoms.values())
    for g in range(model.ngeom):
        ct, ca = int(model.geom_contype[g]), int(model.geom_conaffinity[g])
        if g in robot:
            assert (ct & ca) == 0
        else:
            assert (ct, ca) == (ENV_CONTYPE, ENV_CONAFFINITY)
    assert set(info.env_surfaces) == set(environment_surfaces(env))


def test_pads_rest_at_the_feet_and_table_top(module, q_stance, sim_cfg, pinrobot) -> None:
    model, info = build_scene(module, sim_cfg, pads_env(), q_stance)
    assert set(info.pads) == {"LeftFootPad", "RightFootPad"}
    assert info.floor_z == pytest.approx(-0.05)
    for pad in info.pads.values():
        sole = pinrobot.frame_pose(q_stance, pad.under)
        np.testing.assert_allclose(pad.rest_position, sole.translation, atol=1e-9)
        np.testing.assert_allclose(pad.rest_rotation, sole.rotation, atol=1e-9)
        assert abs(pad.rest_position[2]) < 2e-4  # soles (and pad tops) at z = 0
    model, info = build_scene(module, sim_cfg, table_env(), q_stance)
    R, p, _ = info.env_surfaces["TableTop"]
    np.testing.assert_allclose(info.pads["TablePad"].rest_position, p, atol=1e-12)
    np.testing.assert_allclose(info.pads["TablePad"].rest_rotation, R, atol=1e-12)


def test_joint_map_round_trips(module, pinrobot, q_stance, sim_cfg) -> None:
    sim = Simulator(module, sim_cfg, rigid_env(), [], q_stance)
    jm = sim.joint_map()
    assert list(jm) == [pinrobot.model.names[j] for j in range(2, pinrobot.model.njoints)]
    for name, idx in jm.items():
        jid = pinrobot.model.getJointId(name)
        assert idx["q"] == pinrobot.model.idx_qs[jid] and idx["v"] == pinrobot.model.idx_vs[jid]
        mj_joint = sim.model.joint(name)
        assert idx["qpos"] == mj_joint.qposadr[0] and idx["qvel"] == mj_joint.dofadr[0]
        assert sim.model.actuator(idx["actuator"]).name == name
        assert sim.model.actuator_trnid[idx["actuator"], 0] == mj_joint.id


def test_reset_observe_round_trip_matches_pinocchio_kinematics(module, pinrobot, q_stance, sim_cfg) -> None:
    rng = np.random.default_rng(7)
    sim = Simulator(module, sim_cfg, rigid_env(), [], q_stance)
    m, d = sim.model, sim.data
    for _ in range(3):
        q = q_stance.copy()
        q[7:] += rng.uniform(-0.2, 0.2, q.size - 7)
        q[:3] += rng.uniform(-0.5, 0.5, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        v = rng.normal(size=pinrobot.model.nv)  # random base twist (local) and joint velocities
        sim.reset(q, v)
        s = sim.observe()
        np.testing.assert_allclose(s.q, q, atol=1e-12)
        np.testing.assert_allclose(s.v, v, atol=1e-12)
        base = pin.XYZQUATToSE3(q[:7])
        np.testing.assert_allclose(s.base_rotation, base.rotation, atol=1e-12)
        np.testing.assert_allclose(s.base_linear_velocity, base.rotation @ v[:3], atol=1e-12)
        np.testing.assert_allclose(s.base_angular_velocity, base.rotation @ v[3:6], atol=1e-12)
        for surface, sid in sim.info.surface_sites.items():
            pose = pinrobot.frame_pose(q, surface)
            vel = pinrobot.frame_velocity(q, v, surface)
            mj_vel = np.zeros(6)  # [angular, linear], world frame, at the site
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, sid, mj_vel, 0)
            np.testing.assert_allclose(d.site_xpos[sid], pose.translation, atol=1e-12)
            np.testing.assert_allclose(d.site_xmat[sid].reshape(3, 3), pose.rotation, atol=1e-12)
            np.testing.assert_allclose(mj_vel[3:], vel.linear, atol=1e-12)
            np.testing.assert_allclose(mj_vel[:3], vel.angular, atol=1e-12)
        pin.centerOfMass(pinrobot.model, pinrobot.data, q, v)
        np.testing.assert_allclose(s.com, pinrobot.data.com[0], atol=1e-12)
        np.testing.assert_allclose(s.com_velocity, pinrobot.data.vcom[0], atol=1e-12)


def test_imu_reads_gravity_at_rest(module, q_stance, sim_cfg) -> None:
    sim = Simulator(module, sim_cfg, rigid_env(), [], q_stance)
    sim.step(1000)
    s = sim.observe()
    np.testing.assert_allclose(s.imu.orientation, s.q[3:7], atol=1e-12)  # IMU site = base frame on PELVIS_S
    np.testing.assert_allclose(s.base_rotation @ s.imu.linear_acceleration, [0.0, 0.0, 9.81], atol=0.05)
    np.testing.assert_allclose(s.imu.angular_velocity, s.v[3:6], atol=1e-9)


def test_visual_meshes_are_display_only(module, q_stance, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("FSM_BALANCE_CACHE", str(tmp_path))
    from fsm_balance.sim.config import SimulationConfig
    from fsm_balance.sim.scene import VISUAL_GROUP

    model, info = build_scene(module, SimulationConfig(visual_meshes=True), rigid_env(), q_stance)
    assert model.nmesh == 35 and len(list((tmp_path / "meshes").glob("*.stl"))) == 35
    assert model.body_subtreemass[info.root_body_id] == pytest.approx(62.4, rel=1e-9)
    visual = [g for g in range(model.ngeom) if model.geom_group[g] == VISUAL_GROUP]
    assert len(visual) == 35 and all(model.geom_contype[g] == 0 == model.geom_conaffinity[g] for g in visual)


def test_an_objects_contact_timeconst_wins_over_the_robots(module, q_stance, sim_cfg) -> None:
    """A soft table under stiff soles: the table's geoms (and its pad's) carry their own solref at priority 1."""
    base = table_env()
    soft = dataclasses.replace(base.objects["Table"], contact_timeconst=0.01)
    env = dataclasses.replace(base, objects={"Table": soft})
    model, info = build_scene(module, sim_cfg, env, q_stance)
    table_geoms = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in ("Table_geom", "TablePad_geom")}
    for g in table_geoms:
        assert model.geom_solref[g].tolist() == [0.01, 1.0] and model.geom_priority[g] == 1
    for g in info.surface_geoms.values():  # the robot's, and the floor's, keep the simulation's
        assert model.geom_solref[g][0] == pytest.approx(sim_cfg.solref_timeconst) and model.geom_priority[g] == 0
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor_geom")
    assert model.geom_solref[floor][0] == pytest.approx(sim_cfg.solref_timeconst)
