"""The MuJoCo scene: the robot from the module's URDF text, the floor, pads and objects (MjSpec).

What is built and why:
- The URDF's mesh ``<visual>``/``<collision>`` elements are stripped (MuJoCo cannot read .dae);
  every link keeps its URDF inertia. ``fusestatic`` is off so every URDF link (``base_link``,
  sensor links, ...) stays a MuJoCo body of the same name: configs may name any of them.
- A freejoint goes on the URDF root link, so the freejoint pose is pinocchio's free-flyer
  frame. MuJoCo couples the ``<mimic>`` joints with equality constraints; only non-mimic
  joints get an actuator.
- Collision: one thin box per module surface (soles, palms), inside its body with its outer
  face on the surface plane; a point surface (size [0, 0], a quadruped's foot) gets a sphere of
  diameter ``ROBOT_GEOM_THICKNESS`` touching the plane at the surface origin (one contact point,
  condim 3: no moment, so a pad's hinge springs do not act through it). Robot geoms have ``contype=1, conaffinity=0``, environment geoms
  ``contype=0, conaffinity=1``: robot–environment pairs collide, robot–robot and
  environment–environment pairs never do.
- Actuators: one per non-mimic joint, ``force = ctrl - kp q - kv qdot`` (gain 1, affine bias).
  The simulator writes ``ctrl = kp q_ref + kv v_ref`` (position mode) or ``ctrl = tau`` with the
  bias zeroed (torque mode, QP joints). The servo's damping stays inside MuJoCo's implicit
  integration (``implicitfast`` differentiates actuator bias in qdot), which keeps kv stable at
  1 ms, and one ``mj_step`` call covers many substeps without Python in the loop.
- A pad is a gravity-compensated body on 3 slide + 3 hinge joints with stiffness/damping
  (``springref`` 0 = rest pose), about its top-face centre, axes of its rest frame.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import mujoco
import numpy as np

from fsm_balance.errors import RobotModuleError, SimulationError
from fsm_balance.robot.module import RobotModule, Surface, rpy_to_matrix
from fsm_balance.sim.meshes import mujoco_mesh_file, parse_visuals
from fsm_balance.sim.config import (
    FLOOR_SURFACE,
    EnvironmentConfig,
    ObjectConfig,
    PadConfig,
    SimulationConfig,
    environment_surfaces,
)

ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 0
ENV_CONTYPE, ENV_CONAFFINITY = 0, 1
ROBOT_GEOM_THICKNESS = 0.01  # [m] depth of the sole/palm collision boxes, diameter of a point surface's sphere
FLOOR_PAD_MARGIN = 0.03  # [m] a foot pad exceeds the sole rectangle by this on each side
PAD_JOINT_AXES = ("x", "y", "z")
FREEJOINT_NAME = "root_freejoint"
VISUAL_GROUP = 2  # MuJoCo geom group of the display meshes
IMU_SITE = "imu"

_INTEGRATORS = {
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
}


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


def _mat_to_quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def inward_sign(surface: Surface) -> float:
    """+1 when the surface's z points into its body (the body origin is on the +z side), else -1.

    The sole/palm collision box lies on that side of the surface plane, inside the link.
    """
    origin_in_surface = surface.rotation.T @ (-surface.translation)
    return -1.0 if origin_in_surface[2] < 0.0 else 1.0


def _strip_urdf(module: RobotModule) -> tuple[str, str]:
    """The URDF for MuJoCo (no mesh geometry, fusestatic off) and the name of its root link."""
    root = ET.fromstring(module.urdf_text)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for el in root.findall("mujoco"):
        root.remove(el)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", {"fusestatic": "false", "discardvisual": "false", "balanceinertia": "false"})
    children = {j.find("child").get("link") for j in root.findall("joint") if j.find("child") is not None}
    roots = [link.get("name", "") for link in root.findall("link") if link.get("name") not in children]
    if len(roots) != 1:
        raise RobotModuleError(f"robot '{module.name}': the URDF must have exactly one root link, found {roots}")
    return ET.tostring(root, encoding="unicode"), roots[0]


def _add_pad(
    spec: mujoco.MjSpec,
    parent: mujoco.MjsBody,
    name: str,
    pad: PadConfig,
    pos: np.ndarray,
    R: np.ndarray,
    size_xy: tuple[float, float],
    friction: float,
    solref: list[float],
) -> None:
    """A pad body under ``parent`` with its rest frame (top-face centre) at (pos, R) in the parent."""
    k_lin, d_lin, k_ang, d_ang = pad.stiffness_damping()
    sx, sy = size_xy
    t = pad.thickness
    body = parent.add_body(name=name, pos=list(pos), quat=list(_mat_to_quat(R)))
    body.gravcomp = 1.0
    body.explicitinertial = True
    body.mass = pad.mass
    body.inertia = [pad.mass * (sy**2 + t**2) / 12.0, pad.mass * (sx**2 + t**2) / 12.0, pad.mass * (sx**2 + sy**2) / 12.0]
    body.ipos = [0.0, 0.0, -t / 2.0]
    for kind, ks, ds in (("slide", k_lin, d_lin), ("hinge", k_ang, d_ang)):
        jtype = mujoco.mjtJoint.mjJNT_SLIDE if kind == "slide" else mujoco.mjtJoint.mjJNT_HINGE
        for i, ax in enumerate(PAD_JOINT_AXES):
            axis = [0.0, 0.0, 0.0]
            axis[i] = 1.0
            body.add_joint(
                name=f"{name}_{kind}_{ax}", type=jtype, axis=axis, pos=[0.0, 0.0, 0.0],
                stiffness=[float(ks[i]), 0.0, 0.0], damping=[float(ds[i]), 0.0, 0.0], springref=0.0,
            )
    body.add_geom(
        name=f"{name}_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=[sx / 2.0, sy / 2.0, t / 2.0],
        pos=[0.0, 0.0, -t / 2.0], contype=ENV_CONTYPE, conaffinity=ENV_CONAFFINITY, condim=3,
        friction=[friction, 0.005, 0.0001], solref=solref, rgba=[0.9, 0.6, 0.2, 0.8],
    )


def _add_object(spec: mujoco.MjSpec, name: str, obj: ObjectConfig, solref: list[float]) -> None:
    R = rpy_to_matrix(obj.rpy)
    body = spec.worldbody.add_body(name=name, pos=list(obj.position), quat=list(_mat_to_quat(R)))
    sx, sy, sz = obj.size
    t = obj.pad.thickness if obj.pad is not None else 0.0
    body.add_geom(
        name=f"{name}_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=[sx / 2.0, sy / 2.0, (sz - t) / 2.0],
        pos=[0.0, 0.0, -t / 2.0], contype=ENV_CONTYPE, conaffinity=ENV_CONAFFINITY, condim=3,
        friction=[obj.friction, 0.005, 0.0001], solref=solref, rgba=[0.55, 0.45, 0.35, 1.0],
    )
    if obj.pad is not None:
        size_xy = obj.pad.size if obj.pad.size is not None else (sx, sy)
        friction = obj.pad.friction if obj.pad.friction is not None else obj.friction
        _add_pad(spec, body, f"{name}Pad", obj.pad, np.array([0.0, 0.0, sz / 2.0]), np.eye(3), size_xy, friction, solref)


def _robot_spec(module: RobotModule, sim: SimulationConfig) -> tuple[mujoco.MjSpec, str]:
    """The robot part of the scene plus options, sensors and actuators (no environment yet)."""
    text, root_link = _strip_urdf(module)
    try:
        spec = mujoco.MjSpec.from_string(text)
    except ValueError as exc:
        raise RobotModuleError(f"robot '{module.name}': MuJoCo cannot load the URDF: {exc}") from None
    spec.option.timestep = sim.timestep
    spec.option.integrator = _INTEGRATORS[sim.integrator]
    spec.option.noslip_iterations = sim.noslip_iterations  # 0: MuJoCo's default (soft contacts creep)
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET  # keep diverged data: we report it
    root = spec.body(root_link)
    root.add_freejoint(name=FREEJOINT_NAME)
    solref = [sim.solref_timeconst, 1.0]

    servo = module.config.servo
    for jname in module.actuated_joints:
        uj = module.joints[jname]
        j = spec.joint(jname)
        j.armature = servo.armature
        lo, hi = uj.lower, uj.upper
        if np.isfinite(lo) and np.isfinite(hi) and uj.type != "continuous":
            j.range = [lo, hi]
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        # MuJoCo's URDF import turns <limit effort> into a joint actuator-force range: keep it only if asked
        if sim.torque_limits and np.isfinite(uj.effort):
            j.actfrcrange = [-uj.effort, uj.effort]
            j.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        else:
            j.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
    for sname, s in module.surfaces.items():
        body = spec.body(s.body)
        if body is None:
            raise RobotModuleError(f"robot '{module.name}': surface '{sname}' is on unknown body '{s.body}'")
        quat = list(_mat_to_quat(s.rotation))
        body.add_site(name=sname, pos=list(s.translation), quat=quat, size=[0.005, 0.005, 0.005])
        sx, sy = s.size
        side = inward_sign(s)
        body.add_geom(
            name=f"{sname}_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE if s.point else mujoco.mjtGeom.mjGEOM_BOX,
            size=[ROBOT_GEOM_THICKNESS / 2.0] * 3 if s.point else [sx / 2.0, sy / 2.0, ROBOT_GEOM_THICKNESS / 2.0],
            pos=list(s.translation + s.rotation @ np.array([0.0, 0.0, side * ROBOT_GEOM_THICKNESS / 2.0])), quat=quat,
            contype=ROBOT_CONTYPE, conaffinity=ROBOT_CONAFFINITY, condim=3, friction=[0.0, 0.0, 0.0],
            solref=solref, mass=0.0, density=0.0, rgba=[0.2, 0.4, 0.9, 0.8],
        )
    if sim.visual_meshes:
        _add_visuals(spec, module)
    for fname, fs in module.config.force_sensors.items():
        for kind, stype in (("force", mujoco.mjtSensor.mjSENS_FORCE), ("torque", mujoco.mjtSensor.mjSENS_TORQUE)):
            spec.add_sensor(name=f"{fname}_{kind}", type=stype, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=fs.surface)
    if module.config.imu_body:
        spec.body(module.config.imu_body).add_site(name=IMU_SITE, size=[0.005, 0.005, 0.005])
        for kind, stype in (("gyro", mujoco.mjtSensor.mjSENS_GYRO), ("acc", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
                            ("quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT)):
            spec.add_sensor(name=f"{IMU_SITE}_{kind}", type=stype, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=IMU_SITE)

    locked = set(module.config.locked_joints)
    for jname in module.actuated_joints:
        uj = module.joints[jname]
        if uj.mimic is not None:
            continue
        gains = servo.per_joint.get(jname)
        kp, kv = (gains.kp, gains.kv) if gains is not None else (servo.kp, servo.kv)
        motor = sim.control_mode == "torque" and jname not in locked
        act = spec.add_actuator(name=jname, target=jname, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = 1.0
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm[:3] = [0.0, 0.0, 0.0] if motor else [0.0, -kp, -kv]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
    return spec, root_link


def _add_visuals(spec: mujoco.MjSpec, module: RobotModule) -> None:
    """The URDF visuals as display-only geoms: group 2, no collision, no mass (link inertias stay the URDF's)."""
    kinds = {"mesh": mujoco.mjtGeom.mjGEOM_MESH, "box": mujoco.mjtGeom.mjGEOM_BOX,
             "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER, "sphere": mujoco.mjtGeom.mjGEOM_SPHERE}
    meshes: dict[tuple[str, tuple[float, ...]], str] = {}
    for i, vis in enumerate(parse_visuals(module.urdf_text)):
        body = spec.body(vis.link)
        if body is None:
            continue
        geom = body.add_geom(
            name=f"{vis.link}_visual{i}", type=kinds[vis.kind], pos=list(vis.xyz),
            quat=list(_mat_to_quat(rpy_to_matrix(vis.rpy))), contype=0, conaffinity=0, group=VISUAL_GROUP,
            mass=0.0, density=0.0, rgba=list(vis.rgba),
        )
        if vis.kind == "mesh":
            key = (str(vis.mesh), vis.scale)
            if key not in meshes:
                meshes[key] = f"visual_mesh{len(meshes)}"
                mesh = spec.add_mesh(name=meshes[key], file=str(mujoco_mesh_file(str(vis.mesh))), scale=list(vis.scale))
                mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
            geom.meshname = meshes[key]
        elif vis.kind == "box":
            geom.size = [v / 2.0 for v in vis.size]
        elif vis.kind == "cylinder":
            geom.size = [vis.size[0], vis.size[1] / 2.0, 0.0]
        else:
            geom.size = [vis.size[0], 0.0, 0.0]


def _compile(spec: mujoco.MjSpec, what: str) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as exc:
        raise SimulationError(f"MuJoCo cannot compile the {what}: {exc}") from None


def qpos_from_pinocchio(model: mujoco.MjModel, info: SceneInfo, q: np.ndarray) -> np.ndarray:
    """A full MuJoCo qpos from a pinocchio q: base, QP joints, held joints at reference, mimic, pads at rest."""
    q = np.asarray(q, dtype=float)
    lay = info.layout
    if q.shape != (lay.nq,):
        raise SimulationError(f"q must have {lay.nq} entries (pinocchio order), got shape {q.shape}")
    qpos = model.qpos0.copy()
    a = info.free_qpos_adr
    qpos[a : a + 3] = q[0:3]
    quat = np.array([q[6], q[3], q[4], q[5]])
    norm = np.linalg.norm(quat)
    if not np.isfinite(norm) or norm < 1e-9:
        raise SimulationError(f"q has an invalid base quaternion {q[3:7].tolist()}")
    qpos[a + 3 : a + 7] = quat / norm
    qpos[info.pin_qpos_adr] = joint_angles(lay, q)
    for name, ref in zip(info.held_joints, info.held_reference):
        qpos[info.joints[name].qpos_adr] = ref
    for follower, leader, mult, offset in info.mimic_rows:
        qpos[follower] = mult * qpos[leader] + offset
    for pad in info.pads.values():
        qpos[pad.qpos_adr] = 0.0
    return qpos


def joint_angles(layout: PinocchioLayout, q: np.ndarray) -> np.ndarray:
    """Joint angles [rad] of the QP joints (pinocchio order) from a pinocchio q."""
    out = q[layout.idx_q].astype(float)
    cont = layout.nq_joint == 2
    if cont.any():
        iq = layout.idx_q[cont]
        out[cont] = np.arctan2(q[iq + 1], q[iq])
    return out


def build_scene(
    module: RobotModule,
    simulation_cfg: SimulationConfig,
    environment_cfg: EnvironmentConfig,
    q0: np.ndarray,
) -> tuple[mujoco.MjModel, SceneInfo]:
    """Compile the scene; floor pads are placed at the foot surfaces' poses for ``q0`` (pinocchio order)."""
    spec, root_link = _robot_spec(module, simulation_cfg)
    solref = [simulation_cfg.solref_timeconst, 1.0]
    floor = environment_cfg.floor
    pad_cfg = floor.pad()
    floor_z = -pad_cfg.thickness if pad_cfg is not None else 0.0
    spec.worldbody.add_geom(
        name=f"{FLOOR_SURFACE}_geom", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05], pos=[0.0, 0.0, floor_z],
        contype=ENV_CONTYPE, conaffinity=ENV_CONAFFINITY, condim=3, friction=[floor.friction, 0.005, 0.0001],
        solref=solref, rgba=[0.8, 0.8, 0.8, 1.0],
    )
    for oname, obj in environment_cfg.objects.items():
        if spec.body(oname) is not None:
            raise SimulationError(f"object name '{oname}' is also a robot body name")
        _add_object(spec, oname, obj, solref)

    pad_under: dict[str, str] = {}
    if pad_cfg is not None:
        model = _compile(spec, "robot scene")
        info = _scene_info(module, model, root_link, simulation_cfg, environment_cfg, floor_z, {})
        data = mujoco.MjData(model)
        data.qpos[:] = qpos_from_pinocchio(model, info, q0)
        mujoco.mj_kinematics(model, data)
        for foot in module.config.feet:
            sid = info.surface_sites[foot]
            R = data.site_xmat[sid].reshape(3, 3).copy()
            p = data.site_xpos[sid].copy()
            s = module.surfaces[foot]
            size_xy = pad_cfg.size if pad_cfg.size is not None else (s.size[0] + 2 * FLOOR_PAD_MARGIN, s.size[1] + 2 * FLOOR_PAD_MARGIN)
            name = f"{foot}Pad"
            # the pad's top face lies on the sole, its z pointing into the foot
            R_pad = R if inward_sign(s) > 0 else R @ rpy_to_matrix((np.pi, 0.0, 0.0))
            _add_pad(spec, spec.worldbody, name, pad_cfg, p, R_pad, size_xy, floor.friction, solref)
            pad_under[name] = foot
    model = _compile(spec, "scene")
    return model, _scene_info(module, model, root_link, simulation_cfg, environment_cfg, floor_z, pad_under)


def _scene_info(
    module: RobotModule,
    model: mujoco.MjModel,
    root_link: str,
    sim: SimulationConfig,
    env: EnvironmentConfig,
    floor_z: float,
    pad_under: dict[str, str],
) -> SceneInfo:
    def jid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def bid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

    mimic: dict[int, tuple[int, float, float]] = {}
    for e in range(model.neq):
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT:
            mimic[int(model.eq_obj1id[e])] = (int(model.eq_obj2id[e]), float(model.eq_data[e][1]), float(model.eq_data[e][0]))
    joints: dict[str, JointMap] = {}
    for name in module.actuated_joints:
        j = jid(name)
        if j < 0:
            raise RobotModuleError(f"robot '{module.name}': joint '{name}' is missing from the MuJoCo model")
        act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        mm = mimic.get(j)
        joints[name] = JointMap(
            name, int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j]), act,
            (model.joint(mm[0]).name, mm[1], mm[2]) if mm is not None else None,
        )
    mimic_rows = [
        (int(model.jnt_qposadr[f]), int(model.jnt_qposadr[lead]), mult, off) for f, (lead, mult, off) in mimic.items()
    ]
    layout = pinocchio_layout(module)
    missing = [n for n in layout.joint_names if n not in joints]
    if missing:
        raise RobotModuleError(f"robot '{module.name}': QP joints {missing} are not movable joints of the URDF")
    nonact = [n for n in layout.joint_names if joints[n].actuator < 0]
    if nonact:
        raise RobotModuleError(f"robot '{module.name}': QP joints {nonact} are mimic joints; lock them or their leader")
    qp = set(layout.joint_names)
    held = [n for n in module.actuated_joints if n not in qp and joints[n].actuator >= 0]
    root_id = bid(root_link)
    free = jid(FREEJOINT_NAME)

    surface_sites = {s: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in module.surfaces}
    surface_geoms = {s: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{s}_geom") for s in module.surfaces}
    robot_bodies = np.array([b for b in range(model.nbody) if _is_descendant(model, b, root_id)], int)
    force_sensors = {}
    for fname, fs in module.config.force_sensors.items():
        sid = surface_sites[fs.surface]
        body = int(model.site_bodyid[sid])
        f_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{fname}_force")
        t_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{fname}_torque")
        subtree = np.array([b for b in robot_bodies if _is_descendant(model, b, body)], int)
        force_sensors[fname] = ForceSensorInfo(
            fname, fs.surface, int(model.sensor_adr[f_id]), int(model.sensor_adr[t_id]), sid, body, subtree
        )
    imu = None
    imu_site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, IMU_SITE)
    if imu_site >= 0:
        adr = {k: int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{IMU_SITE}_{k}")])
               for k in ("gyro", "acc", "quat")}
        imu = ImuInfo(imu_site, adr["gyro"], adr["acc"], adr["quat"])

    pads: dict[str, PadInfo] = {}
    pad_sources: dict[str, tuple[str, PadConfig]] = {}
    if env.floor.pad() is not None:
        for name in pad_under:
            pad_sources[name] = (FLOOR_SURFACE, env.floor.pad())  # type: ignore[assignment]
    for oname, obj in env.objects.items():
        if obj.pad is not None:
            pad_sources[f"{oname}Pad"] = (oname, obj.pad)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for name, (support, cfg) in pad_sources.items():
        b = bid(name)
        jids = [jid(f"{name}_{kind}_{ax}") for kind in ("slide", "hinge") for ax in PAD_JOINT_AXES]
        k_lin, d_lin, k_ang, d_ang = cfg.stiffness_damping()
        pads[name] = PadInfo(
            name, support, pad_under.get(name), b, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{name}_geom"),
            np.array([model.jnt_qposadr[j] for j in jids], int), np.array([model.jnt_dofadr[j] for j in jids], int),
            np.concatenate([k_lin, k_ang]), np.concatenate([d_lin, d_ang]),
            data.xmat[b].reshape(3, 3).copy(), data.xpos[b].copy(),
        )
    robot_set = set(robot_bodies.tolist())
    env_geoms = np.array([g for g in range(model.ngeom) if int(model.geom_bodyid[g]) not in robot_set], int)

    servo = module.config.servo
    kp, kv = np.zeros(model.nu), np.zeros(model.nu)
    for a in range(model.nu):
        gains = servo.per_joint.get(model.actuator(a).name)
        kp[a], kv[a] = (gains.kp, gains.kv) if gains is not None else (servo.kp, servo.kv)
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
        force_sensors=force_sensors, imu=imu, robot_body_ids=robot_bodies, env_geom_ids=env_geoms,
        pads=pads, env_surfaces=environment_surfaces(env), floor_z=floor_z,
        control_mode=sim.control_mode, mimic_rows=mimic_rows,
    )


def _is_descendant(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body > 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return ancestor == 0
