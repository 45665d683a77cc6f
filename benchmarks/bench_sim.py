"""Cost of the MuJoCo simulator: ms per physics step (rigid floor, pads, padded table) and per observe().

Run: python benchmarks/bench_sim.py
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from fsm_balance.robot.module import load_robot_module
from fsm_balance.sim.config import EnvironmentConfig, FloorConfig, ObjectConfig, PadConfig, SimulationConfig
from fsm_balance.sim.simulator import Simulator

PADS = {"linear_stiffness": 2e4, "linear_damping": 500.0, "angular_stiffness": 1500.0, "angular_damping": 7.0}


def stance(module) -> np.ndarray:  # noqa: ANN001
    """Half-sitting, base upright, soles at z = 0 (not levelled: enough for timing)."""
    model = pin.buildModelFromXML(module.qp_urdf_text(), pin.JointModelFreeFlyer())
    q = pin.neutral(model)
    for name, value in module.half_sitting.items():
        if model.existJointName(name):
            q[model.idx_qs[model.getJointId(name)]] = value
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    s = module.surfaces["LeftFoot"]
    sole = data.oMf[model.getFrameId(s.body)].act(s.translation)
    q[2] -= sole[2]
    return q


def bench(label: str, sim: Simulator, q0: np.ndarray, steps: int = 3000, tick: int = 5) -> None:
    sim.reset(q0)
    t0 = time.perf_counter()
    for _ in range(steps // tick):
        sim.step(tick)
    t_step = (time.perf_counter() - t0) / steps
    sim.reset(q0)
    t_obs = 0.0
    for _ in range(steps // tick):
        sim.step(tick)
        t1 = time.perf_counter()
        sim.observe()
        t_obs += time.perf_counter() - t1
    t_obs /= steps // tick
    print(f"{label:<14} step {1e3 * t_step:7.4f} ms   observe (after a step) {1e3 * t_obs:7.4f} ms   fell={sim.fell}")


def main() -> None:
    module = load_robot_module("jvrc1")
    q0 = stance(module)
    sim_cfg = SimulationConfig()
    envs = {
        "rigid": EnvironmentConfig(floor=FloorConfig(type="rigid")),
        "pads": EnvironmentConfig(floor=FloorConfig(type="pads", **PADS)),
        "pads+table": EnvironmentConfig(
            floor=FloorConfig(type="pads", **PADS),
            objects={"Table": ObjectConfig(size=(0.5, 1.0, 0.8), position=(0.7, 0.0, 0.4), pad=PadConfig(**PADS))},
        ),
    }
    for label, env in envs.items():
        t0 = time.perf_counter()
        sim = Simulator(module, sim_cfg, env, [], q0)
        print(f"{label:<14} build {1e3 * (time.perf_counter() - t0):.1f} ms")
        bench(label, sim, q0)


if __name__ == "__main__":
    main()
