"""Pad stiffness units, pushes and falls, divergence, torque mode."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from simhelpers import pads_env, rigid_env

from fsm_balance.errors import SimulationError, UnknownNameError
from fsm_balance.robot.module import RobotModule, ServoConfig
from fsm_balance.sim.config import EnvironmentConfig, FloorConfig, ObjectConfig, PadConfig, PerturbationConfig, SimulationConfig
from fsm_balance.sim.simulator import Simulator

K_LIN, K_ANG = (1.0e4, 2.0e4, 3.0e4), (400.0, 800.0, 1200.0)


def test_pad_static_deflection_is_f_over_k(module, q_stance, sim_cfg) -> None:
    pad = PadConfig(linear_stiffness=K_LIN, linear_damping=300.0, angular_stiffness=K_ANG, angular_damping=5.0)
    env = EnvironmentConfig(objects={"Table": ObjectConfig(size=(0.5, 0.8, 0.7), position=(1.5, 0.0, 0.35), pad=pad)})
    sim = Simulator(module, sim_cfg, env, [], q_stance)
    force, torque = np.array([30.0, -40.0, -200.0]), np.array([4.0, -6.0, 3.0])
    # at the pad's top-face centre (its frame origin), so the force adds no moment about the hinges
    sim.push("TablePad", force, torque, duration=10.0, point=(0.0, 0.0, 0.0))
    sim.step(1500)
    state = sim.observe().pads["TablePad"]
    np.testing.assert_allclose(state.displacement, force / np.array(K_LIN), rtol=2e-3, atol=1e-7)
    np.testing.assert_allclose(state.rotation, torque / np.array(K_ANG), rtol=2e-2, atol=1e-6)
    np.testing.assert_allclose(state.wrench, -np.concatenate([force, torque]), rtol=2e-2, atol=1e-3)
    assert sim.pushes[0].body == "TablePad" and sim.pushes[0].source == "push"


def test_pad_rotation_under_offset_load(module, q_stance, sim_cfg) -> None:
    """A vertical load at an offset tilts the pad by (r x f) / K_ang, as configured (units N.m/rad)."""
    pad = PadConfig(linear_stiffness=K_LIN, linear_damping=300.0, angular_stiffness=K_ANG, angular_damping=5.0)
    env = EnvironmentConfig(objects={"Table": ObjectConfig(size=(0.5, 0.8, 0.7), position=(1.5, 0.0, 0.35), pad=pad)})
    sim = Simulator(module, sim_cfg, env, [], q_stance)
    sim.push("TablePad", (0.0, 0.0, -100.0), duration=10.0, point=(0.05, 0.0, 0.0))
    sim.step(1500)
    state = sim.observe().pads["TablePad"]
    assert state.rotation[1] == pytest.approx(0.05 * 100.0 / K_ANG[1], rel=0.02)  # pitch: moment -r_x f_z about y
    assert state.displacement[2] == pytest.approx(-100.0 / K_LIN[2], rel=0.02)


def test_big_backward_push_makes_servos_only_robot_fall(module, q_stance, sim_cfg) -> None:
    push = PerturbationConfig(at=0.3, body="WAIST_R_S", force=(-400.0, 0.0, 0.0), duration=0.2)
    sim = Simulator(module, sim_cfg, pads_env(), [push], q_stance)
    for _ in range(300):
        sim.step(10)
        if sim.fell:
            break
    s = sim.observe()
    assert s.fell and not s.diverged and sim.stopped
    assert "fell" in s.status
    assert len(sim.pushes) == 1 and sim.pushes[0].time == pytest.approx(0.3) and sim.pushes[0].source == "scenario"
    assert sim.pushes[0].force == (-400.0, 0.0, 0.0)
    assert sim.health().fell and "fell" in sim.health().message
    assert sim.due_perturbations(sim.time) == [push] and sim.due_perturbations(sim.time) == []


def test_push_is_applied_for_its_duration(module, q_stance, sim_cfg) -> None:
    sim = Simulator(module, sim_cfg, rigid_env(), [], q_stance)
    sim.step(100)
    sim.push("WAIST_R_S", (50.0, 0.0, 0.0), duration=0.02)
    body = sim.model.body("WAIST_R_S").id
    sim.step(10)
    assert sim.data.xfrc_applied[body, 0] == 50.0
    sim.step(10)
    sim.step(1)
    assert not sim.data.xfrc_applied.any()
    assert [p.time for p in sim.pushes] == [pytest.approx(0.1)]
    with pytest.raises(UnknownNameError, match="WAIST_R_S"):
        sim.push("WAIST_RS", (1.0, 0.0, 0.0))


def test_divergence_is_reported_not_raised(module, q_stance, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory on warnings
    absurd = RobotModule(module.directory, dataclasses.replace(module.config, servo=ServoConfig(kp=1e9, kv=0.0, armature=0.0)), module.hooks)
    sim = Simulator(absurd, SimulationConfig(torque_limits=False), rigid_env(), [], q_stance)
    q_ref = q_stance.copy()
    q_ref[7:] += 0.05
    sim.set_joint_targets(q_ref)
    for _ in range(50):
        sim.step(5)
    s = sim.observe()
    assert s.diverged and "diverged" in s.status and "BADQACC" in s.status
    assert np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.v))  # last good state restored
    t = sim.time
    sim.step(5)
    assert sim.time == t  # stopped
    with pytest.raises(SimulationError, match="diverged"):
        sim.step(1, raise_on_error=True)


def test_torque_mode_applies_torques(module, q_stance) -> None:
    sim = Simulator(module, SimulationConfig(control_mode="torque"), rigid_env(), [], q_stance)
    n = len(sim.info.layout.joint_names)
    tau = np.linspace(-5.0, 5.0, n)
    sim.set_joint_torques(tau)
    sim.step(1)
    np.testing.assert_allclose(sim.observe().tau, tau, atol=1e-9)
    with pytest.raises(SimulationError, match="position"):
        sim.set_joint_targets(q_stance)
    with pytest.raises(SimulationError, match="entries"):
        sim.set_joint_torques(np.zeros(3))


def test_position_servo_tracks_velocity_feed_forward(module, q_stance, sim_cfg) -> None:
    """ctrl = kp q_ref + kv v_ref: the actuator torque is kp (q_ref - q) + kv (v_ref - qdot) exactly."""
    sim = Simulator(module, sim_cfg, rigid_env(), [], q_stance)
    sim.step(200)
    s = sim.observe()
    jm = sim.joint_map()
    j = jm["WAIST_Y"]
    q_ref, v_ref = s.q.copy(), np.zeros_like(s.v)
    q_ref[j["q"]] += 0.01
    v_ref[j["v"]] = 0.2
    sim.set_joint_targets(q_ref, v_ref)
    s2 = sim.observe()
    kp, kv = module.config.servo.kp, module.config.servo.kv
    expected = kp * (q_ref[j["q"]] - s.q[j["q"]]) + kv * (0.2 - s.v[j["v"]])
    assert s2.tau[list(jm).index("WAIST_Y")] == pytest.approx(expected, rel=1e-9)


def test_floor_pad_friction_and_rigid_default(module, q_stance) -> None:
    sim = Simulator(module, None, None, [], q_stance)
    assert not sim.info.pads and sim.info.floor_z == 0.0
    env = EnvironmentConfig(floor=FloorConfig(type="pads", linear_stiffness=2e4, linear_damping=500.0, angular_stiffness=1500.0,
                                              angular_damping=7.0, friction=0.7, size=(0.4, 0.2)))
    sim = Simulator(module, None, env, [], q_stance)
    geom = sim.model.geom(sim.info.pads["LeftFootPad"].geom_id)
    assert geom.friction[0] == pytest.approx(0.7)
    np.testing.assert_allclose(geom.size[:2], (0.2, 0.1))
