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

import mujoco
import numpy as np

from fsm_balance.errors import RobotModuleError, SimulationError
from fsm_balance.robot.module import RobotModule, Surface, rpy_to_matrix
from fsm_balance.sim.config import (
    FLOOR_SURFACE,
    EnvironmentConfig,
    ObjectConfig,
    PadConfig,
    SimulationConfig,
)
from fsm_balance.sim.meshes import mujoco_mesh_file, parse_visuals
from fsm_balance.sim.scene_info import (
    FREEJOINT_NAME,
    IMU_SITE,
    PAD_JOINT_AXES,
    PinocchioLayout,
    SceneInfo,
    scene_info,
)

ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 0
ENV_CONTYPE, ENV_CONAFFINITY = 0, 1
ROBOT_GEOM_THICKNESS = 0.01  # [m] depth of the sole/palm collision boxes, diameter of a point surface's sphere
FLOOR_PAD_MARGIN = 0.03  # [m] a foot pad exceeds the sole rectangle by this on each side
VISUAL_GROUP = 2  # MuJoCo geom group of the display meshes

_INTEGRATORS = {
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
}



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
    priority: int = 0,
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
        friction=[friction, 0.005, 0.0001], solref=solref, priority=priority, rgba=[0.9, 0.6, 0.2, 0.8],
    )


def _add_object(spec: mujoco.MjSpec, name: str, obj: ObjectConfig, solref: list[float]) -> None:
    """A static box, with its pad; its own ``contact_timeconst`` wins over the robot geoms' (priority 1)."""
    priority = 0
    if obj.contact_timeconst is not None:
        solref, priority = [obj.contact_timeconst, 1.0], 1
    R = rpy_to_matrix(obj.rpy)
    body = spec.worldbody.add_body(name=name, pos=list(obj.position), quat=list(_mat_to_quat(R)))
    sx, sy, sz = obj.size
    t = obj.pad.thickness if obj.pad is not None else 0.0
    body.add_geom(
        name=f"{name}_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=[sx / 2.0, sy / 2.0, (sz - t) / 2.0],
        pos=[0.0, 0.0, -t / 2.0], contype=ENV_CONTYPE, conaffinity=ENV_CONAFFINITY, condim=3,
        friction=[obj.friction, 0.005, 0.0001], solref=solref, priority=priority, rgba=[0.55, 0.45, 0.35, 1.0],
    )
    if obj.pad is not None:
        size_xy = obj.pad.size if obj.pad.size is not None else (sx, sy)
        friction = obj.pad.friction if obj.pad.friction is not None else obj.friction
        _add_pad(spec, body, f"{name}Pad", obj.pad, np.array([0.0, 0.0, sz / 2.0]), np.eye(3), size_xy, friction, solref, priority)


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
        info = scene_info(module, model, root_link, simulation_cfg, environment_cfg, floor_z, {})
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
    return model, scene_info(module, model, root_link, simulation_cfg, environment_cfg, floor_z, pad_under)
