"""Helpers of the simulator tests: a pinocchio QP model with surface frames, a levelled stance, environments."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from fsm_balance.robot.module import RobotModule
from fsm_balance.sim.config import EnvironmentConfig, FloorConfig, ObjectConfig, PadConfig

# thesis §5.4.1 scenario 2 (HRP-4 on pads)
PAD_GAINS = {"linear_stiffness": 2e4, "linear_damping": 500.0, "angular_stiffness": 1500.0, "angular_damping": 7.0}


class PinRobot:
    """A minimal pinocchio wrapper of the QP model with one OP frame per module surface."""

    def __init__(self, module: RobotModule) -> None:
        self.module = module
        self.model = pin.buildModelFromXML(module.qp_urdf_text(), pin.JointModelFreeFlyer())
        for name, s in module.surfaces.items():
            fid = self.model.getFrameId(s.body)
            parent = self.model.frames[fid]
            placement = parent.placement * pin.SE3(s.rotation, s.translation)
            self.model.addFrame(pin.Frame(name, parent.parentJoint, fid, placement, pin.FrameType.OP_FRAME))
        self.data = self.model.createData()
        self.mass = float(pin.computeTotalMass(self.model))

    def q_from_joints(self, joints: dict[str, float], base: np.ndarray | None = None) -> np.ndarray:
        q = pin.neutral(self.model)
        for name, value in joints.items():
            if self.model.existJointName(name):
                q[self.model.idx_qs[self.model.getJointId(name)]] = value
        if base is not None:
            q[:7] = base
        return q

    def frame_pose(self, q: np.ndarray, name: str) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.model.getFrameId(name)]

    def frame_velocity(self, q: np.ndarray, v: np.ndarray, name: str) -> pin.Motion:
        pin.forwardKinematics(self.model, self.data, q, v)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameVelocity(self.model, self.data, self.model.getFrameId(name), pin.LOCAL_WORLD_ALIGNED)

    def levelled_stance(self) -> np.ndarray:
        """Half-sitting with the ankles solved so both soles are flat, soles at z = 0, base upright."""
        q = self.q_from_joints(self.module.half_sitting)
        feet = self.module.config.level_soles
        for _ in range(20):
            err_max = 0.0
            for foot in feet:
                body = self.module.surfaces[foot].body
                side = body.split("_")[0]
                idx = [self.model.idx_qs[self.model.getJointId(f"{side}_ANKLE_{ax}")] for ax in ("R", "P")]
                R = self.frame_pose(q, foot).rotation
                # roll/pitch of the sole (R = Rz Ry Rx); the ankle roll and pitch axes are x and y
                err = np.array([np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1.0, 1.0))])
                err_max = max(err_max, float(np.abs(err).max()))
                q[idx[0]] -= err[0]
                q[idx[1]] -= err[1]
            if err_max < 1e-12:
                break
        z = min(self.frame_pose(q, f).translation[2] for f in feet)
        q[2] -= z
        return q


def rigid_env() -> EnvironmentConfig:
    return EnvironmentConfig(floor=FloorConfig(type="rigid"))


def pads_env() -> EnvironmentConfig:
    return EnvironmentConfig(floor=FloorConfig(type="pads", **PAD_GAINS))


def table_env() -> EnvironmentConfig:
    return EnvironmentConfig(
        floor=FloorConfig(type="rigid"),
        objects={"Table": ObjectConfig(size=(0.5, 1.0, 0.8), position=(0.7, 0.0, 0.4), pad=PadConfig(**PAD_GAINS))},
    )
