"""What the simulator reads from a compiled scene, by name: joints, actuators, F/T sensors, the IMU,
pads and servo gains (:class:`SceneInfo`), and the QP model's q/v layout (:class:`PinocchioLayout`).

:func:`scene_info` only reads the compiled ``mujoco.MjModel`` (and one ``mj_kinematics`` for the
pads' rest poses); :mod:`fsm_balance.sim.scene` builds the model and calls it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from fsm_balance.errors import RobotModuleError
from fsm_balance.robot.module import RobotModule
from fsm_balance.sim.config import (
    FLOOR_SURFACE,
    EnvironmentConfig,
    PadConfig,
    SimulationConfig,
    environment_surfaces,
)

PAD_JOINT_AXES = ("x", "y", "z")
FREEJOINT_NAME = "root_freejoint"
IMU_SITE = "imu"


@dataclass(frozen=True)
class PinocchioLayout:
    """Where each QP joint sits in pinocchio's q and v (free-flyer first: nq = 7 + ..., nv = 6 + ...)."""

    joint_names: list[str]  # QP joints in pinocchio order
    idx_q: np.ndarray  # (n,) first q index of each joint
    idx_v: np.ndarray  # (n,) v index of each joint
    nq_joint: np.ndarray  # (n,) 1 (revolute/prismatic) or 2 (continuous: cos, sin)
    nq: int
    nv: int


def pinocchio_layout(module: RobotModule) -> PinocchioLayout:
    """The q/v layout of the QP model (``module.qp_urdf_text()`` + free-flyer), as pinocchio builds it."""
    import pinocchio as pin

    model = pin.buildModelFromXML(module.qp_urdf_text(), pin.JointModelFreeFlyer())
    names, iq, iv, nqj = [], [], [], []
    for jid in range(2, model.njoints):
        if model.nvs[jid] != 1:
            raise RobotModuleError(f"robot '{module.name}': joint '{model.names[jid]}' has {model.nvs[jid]} dofs; only 1-dof joints are supported")
        names.append(model.names[jid])
        iq.append(model.idx_qs[jid])
        iv.append(model.idx_vs[jid])
        nqj.append(model.nqs[jid])
    return PinocchioLayout(names, np.array(iq, int), np.array(iv, int), np.array(nqj, int), model.nq, model.nv)


@dataclass(frozen=True)
class JointMap:
    """One robot joint in MuJoCo: qpos/qvel addresses, actuator (-1: none), mimic (leader, mult, offset)."""

    name: str
    qpos_adr: int
    dof_adr: int
    actuator: int
    mimic: tuple[str, float, float] | None


@dataclass(frozen=True)
class ForceSensorInfo:
    """An F/T sensor: its surface, sensordata addresses, site, body and the body's subtree."""

    name: str
    surface: str
    force_adr: int
    torque_adr: int
    site_id: int
    body_id: int
    subtree: np.ndarray  # body ids of the sensor body and its descendants


@dataclass(frozen=True)
class ImuInfo:
    site_id: int
    gyro_adr: int
    acc_adr: int
    quat_adr: int


@dataclass(frozen=True)
class PadInfo:
    """A compliant pad: body, its 6 joints (slide x, y, z, hinge x, y, z) and gains per joint."""

    name: str
    support: str  # "floor" or the object's name
    under: str | None  # the robot surface it was placed under (floor pads)
    body_id: int
    geom_id: int
    qpos_adr: np.ndarray  # (6,)
    dof_adr: np.ndarray  # (6,)
    stiffness: np.ndarray  # (6,) [N/m x3, N.m/rad x3]
    damping: np.ndarray  # (6,) [N.s/m x3, N.m.s/rad x3]
    rest_rotation: np.ndarray  # (3, 3) world <- rest frame
    rest_position: np.ndarray  # (3,) [m] world, top-face centre at rest


@dataclass
class SceneInfo:
    """Everything the simulator needs to read/write the compiled model by name."""

    root_body: str
    root_body_id: int
    free_qpos_adr: int
    free_dof_adr: int
    joints: dict[str, JointMap]
    layout: PinocchioLayout
    pin_qpos_adr: np.ndarray  # (n,) MuJoCo qpos address of each QP joint, pinocchio order
    pin_dof_adr: np.ndarray  # (n,) MuJoCo dof address of each QP joint, pinocchio order
    pin_actuator: np.ndarray  # (n,) actuator id of each QP joint, pinocchio order
    held_joints: list[str]  # actuated joints outside the QP (locked), servoed at their reference
    held_actuator: np.ndarray
    held_reference: np.ndarray  # [rad] their reference (half-sitting)
    kp: np.ndarray  # (nu,) [N.m/rad] servo stiffness per actuator
    kv: np.ndarray  # (nu,) [N.m.s/rad] servo damping per actuator
    surface_sites: dict[str, int]
    surface_geoms: dict[str, int]
    force_sensors: dict[str, ForceSensorInfo]
    imu: ImuInfo | None
    robot_body_ids: np.ndarray
    env_geom_ids: np.ndarray
    pads: dict[str, PadInfo]
    env_surfaces: dict[str, tuple[np.ndarray, np.ndarray, tuple[float, float]]]
    floor_z: float
    control_mode: str
    mimic_rows: list[tuple[int, int, float, float]] = field(default_factory=list)  # (qpos follower, qpos leader, mult, offset)



def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    return mujoco.mj_name2id(model, kind, name)


def _joint_maps(module: RobotModule, model: mujoco.MjModel) -> tuple[dict[str, JointMap], list[tuple[int, int, float, float]]]:
    """Each actuated joint of the module in MuJoCo, and the mimic rows (qpos follower, qpos leader, mult, offset)."""
    mimic: dict[int, tuple[int, float, float]] = {}
    for e in range(model.neq):
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT:
            mimic[int(model.eq_obj1id[e])] = (int(model.eq_obj2id[e]), float(model.eq_data[e][1]), float(model.eq_data[e][0]))
    joints: dict[str, JointMap] = {}
    for name in module.actuated_joints:
        j = _id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            raise RobotModuleError(f"robot '{module.name}': joint '{name}' is missing from the MuJoCo model")
        act = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        mm = mimic.get(j)
        joints[name] = JointMap(
            name, int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j]), act,
            (model.joint(mm[0]).name, mm[1], mm[2]) if mm is not None else None,
        )
    rows = [(int(model.jnt_qposadr[f]), int(model.jnt_qposadr[lead]), mult, off) for f, (lead, mult, off) in mimic.items()]
    return joints, rows


def _check_qp_joints(module: RobotModule, layout: PinocchioLayout, joints: dict[str, JointMap]) -> None:
    missing = [n for n in layout.joint_names if n not in joints]
    if missing:
        raise RobotModuleError(f"robot '{module.name}': QP joints {missing} are not movable joints of the URDF")
    nonact = [n for n in layout.joint_names if joints[n].actuator < 0]
    if nonact:
        raise RobotModuleError(f"robot '{module.name}': QP joints {nonact} are mimic joints; lock them or their leader")


def _force_sensors(module: RobotModule, model: mujoco.MjModel, surface_sites: dict[str, int],
                   robot_bodies: np.ndarray) -> dict[str, ForceSensorInfo]:
    out = {}
    for fname, fs in module.config.force_sensors.items():
        sid = surface_sites[fs.surface]
        body = int(model.site_bodyid[sid])
        f_id = _id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{fname}_force")
        t_id = _id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{fname}_torque")
        subtree = np.array([b for b in robot_bodies if is_descendant(model, b, body)], int)
        out[fname] = ForceSensorInfo(fname, fs.surface, int(model.sensor_adr[f_id]), int(model.sensor_adr[t_id]), sid, body, subtree)
    return out


def _imu(model: mujoco.MjModel) -> ImuInfo | None:
    site = _id(model, mujoco.mjtObj.mjOBJ_SITE, IMU_SITE)
    if site < 0:
        return None
    adr = {k: int(model.sensor_adr[_id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{IMU_SITE}_{k}")]) for k in ("gyro", "acc", "quat")}
    return ImuInfo(site, adr["gyro"], adr["acc"], adr["quat"])


def _pads(model: mujoco.MjModel, env: EnvironmentConfig, pad_under: dict[str, str]) -> dict[str, PadInfo]:
    """The floor pads (one under each surface of ``pad_under``) and the objects' pads, with their rest poses."""
    sources: dict[str, tuple[str, PadConfig]] = {}
    floor_pad = env.floor.pad()
    if floor_pad is not None:
        for name in pad_under:
            sources[name] = (FLOOR_SURFACE, floor_pad)
    for oname, obj in env.objects.items():
        if obj.pad is not None:
            sources[f"{oname}Pad"] = (oname, obj.pad)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    pads: dict[str, PadInfo] = {}
    for name, (support, cfg) in sources.items():
        b = _id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        jids = [_id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{name}_{kind}_{ax}") for kind in ("slide", "hinge") for ax in PAD_JOINT_AXES]
        k_lin, d_lin, k_ang, d_ang = cfg.stiffness_damping()
        pads[name] = PadInfo(
            name, support, pad_under.get(name), b, _id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{name}_geom"),
            np.array([model.jnt_qposadr[j] for j in jids], int), np.array([model.jnt_dofadr[j] for j in jids], int),
            np.concatenate([k_lin, k_ang]), np.concatenate([d_lin, d_ang]),
            data.xmat[b].reshape(3, 3).copy(), data.xpos[b].copy(),
        )
    return pads


def _servo_gains(module: RobotModule, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kv) per actuator: the module's per-joint gains, else its default."""
    servo = module.config.servo
    kp, kv = np.zeros(model.nu), np.zeros(model.nu)
    for a in range(model.nu):
        gains = servo.per_joint.get(model.actuator(a).name)
        kp[a], kv[a] = (gains.kp, gains.kv) if gains is not None else (servo.kp, servo.kv)
    return kp, kv


def scene_info(module: RobotModule, model: mujoco.MjModel, root_link: str, sim: SimulationConfig, env: EnvironmentConfig,
               floor_z: float, pad_under: dict[str, str]) -> SceneInfo:
    """Read the compiled scene by name (``pad_under``: floor pad name -> the robot surface it lies under)."""
    joints, mimic_rows = _joint_maps(module, model)
    layout = pinocchio_layout(module)
    _check_qp_joints(module, layout, joints)
    qp = set(layout.joint_names)
    held = [n for n in module.actuated_joints if n not in qp and joints[n].actuator >= 0]
    root_id = _id(model, mujoco.mjtObj.mjOBJ_BODY, root_link)
    free = _id(model, mujoco.mjtObj.mjOBJ_JOINT, FREEJOINT_NAME)
    surface_sites = {s: _id(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in module.surfaces}
    surface_geoms = {s: _id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{s}_geom") for s in module.surfaces}
    robot_bodies = np.array([b for b in range(model.nbody) if is_descendant(model, b, root_id)], int)
    robot_set = set(robot_bodies.tolist())
    env_geoms = np.array([g for g in range(model.ngeom) if int(model.geom_bodyid[g]) not in robot_set], int)
    kp, kv = _servo_gains(module, model)
    return SceneInfo(
        root_body=root_link, root_body_id=root_id,
        free_qpos_adr=int(model.jnt_qposadr[free]), free_dof_adr=int(model.jnt_dofadr[free]),
        joints=joints, layout=layout,
        pin_qpos_adr=np.array([joints[n].qpos_adr for n in layout.joint_names], int),
        pin_dof_adr=np.array([joints[n].dof_adr for n in layout.joint_names], int),
        pin_actuator=np.array([joints[n].actuator for n in layout.joint_names], int),
        held_joints=held, held_actuator=np.array([joints[n].actuator for n in held], int),
        held_reference=np.array([module.half_sitting[n] for n in held], float),
        kp=kp, kv=kv, surface_sites=surface_sites, surface_geoms=surface_geoms,
        force_sensors=_force_sensors(module, model, surface_sites, robot_bodies), imu=_imu(model),
        robot_body_ids=robot_bodies, env_geom_ids=env_geoms,
        pads=_pads(model, env, pad_under), env_surfaces=environment_surfaces(env), floor_z=floor_z,
        control_mode=sim.control_mode, mimic_rows=mimic_rows,
    )


def is_descendant(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    """True if ``body`` is ``ancestor`` or below it in the kinematic tree (every body is below the world, 0)."""
    while body > 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return ancestor == 0
