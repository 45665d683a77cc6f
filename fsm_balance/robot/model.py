"""The QP robot as a pinocchio model: kinematics, jacobians and dynamics cached once per tick.

:class:`RobotModel` is built from :meth:`RobotModule.qp_urdf_text` (locked joints fixed) with a
free-flyer root, plus one OP frame per module surface (named like the surface). Conventions
(DESIGN.md): pinocchio order, ``q = [p_base, quat_base (xyzw), joints]``, ``v = [v_base, w_base,
joints]`` with the base twist in the base (LOCAL) frame. Frame jacobians are LOCAL_WORLD_ALIGNED
(origin at the frame, axes of the world), linear rows first; ``frame_jdot_v`` is the matching
*classical* acceleration bias ``J̇ v`` (the frame origin's acceleration when ``q̈ = 0``), so that
``[p̈; ω̇] = J q̈ + J̇ v``.

``update(q, v)`` runs forward kinematics (with ``v`` and a zero acceleration, which makes
pinocchio's accelerations the bias terms), the joint jacobians, the frame placements and the CoM
quantities in one pass (a single ``computeJointJacobians`` that every frame jacobian is read
from); frame poses, velocities, jacobians and J̇ v, the mass matrix, the nonlinear effects and the
Coriolis matrix are computed on first request and cached until the next ``update``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from fsm_balance.errors import RobotModuleError, UnknownNameError
from fsm_balance.robot.module import RobotModule

Array = NDArray[np.float64]


class RobotModel:
    """pinocchio wrapper of the QP robot (see the module docstring for conventions)."""

    def __init__(self, module: RobotModule, *, armature: bool = True) -> None:
        """Build the model; ``armature`` adds the module's reflected rotor inertia to M's joint diagonal."""
        self.module = module
        try:
            model = pin.buildModelFromXML(module.qp_urdf_text(), pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as exc:
            raise RobotModuleError(f"robot '{module.name}': pinocchio cannot build the QP model: {exc}") from None
        for name, surface in module.surfaces.items():
            if model.existFrame(name):
                raise RobotModuleError(f"robot '{module.name}': surface '{name}' has the name of an existing frame")
            if not model.existFrame(surface.body):
                raise RobotModuleError(f"robot '{module.name}': surface '{name}' is on unknown body '{surface.body}'")
            body = model.frames[model.getFrameId(surface.body)]
            placement = body.placement * pin.SE3(surface.rotation, surface.translation)
            model.addFrame(
                pin.Frame(name, body.parentJoint, model.getFrameId(surface.body), placement, pin.FrameType.OP_FRAME)
            )
        self.joint_names: list[str] = [str(n) for n in list(model.names)[2:]]
        for jid in range(2, model.njoints):
            if model.joints[jid].nq != 1 or model.joints[jid].nv != 1:
                raise RobotModuleError(
                    f"robot '{module.name}': joint '{model.names[jid]}' is not a 1-dof joint "
                    "(only revolute/prismatic joints are supported in the QP model)"
                )
        limits = [module.joints[name] for name in self.joint_names]
        self.lower_position_limit: Array = np.array([j.lower for j in limits])  # [rad]
        self.upper_position_limit: Array = np.array([j.upper for j in limits])  # [rad]
        self.velocity_limit: Array = np.array([j.velocity for j in limits])  # [rad/s]
        self.effort_limit: Array = np.array([j.effort for j in limits])  # [N.m]
        self.armature: float = float(module.config.servo.armature) if armature else 0.0  # [kg.m^2]
        model.armature[6:] = self.armature
        self.model: pin.Model = model
        self.data: pin.Data = model.createData()
        self.nq: int = model.nq
        self.nv: int = model.nv
        self.mass: float = float(pin.computeTotalMass(model))  # [kg]
        self._q_index = {n: model.joints[model.getJointId(n)].idx_q for n in self.joint_names}
        self._v_index = {n: model.joints[model.getJointId(n)].idx_v for n in self.joint_names}
        self._frame_ids: dict[str, int] = {}
        self._zero_a = np.zeros(self.nv)
        self.tick = 0  # incremented by every update(); tasks key their caches on it
        self._half_sitting: Array | None = None
        self.q: Array = pin.neutral(model)
        self.v: Array = np.zeros(self.nv)
        self.update(self.half_sitting_q(), np.zeros(self.nv))

    # ---- names and indices ---------------------------------------------------------------
    @property
    def n_joints(self) -> int:
        return self.nv - 6

    def q_index(self, joint: str) -> int:
        """Index of ``joint`` in q."""
        try:
            return self._q_index[joint]
        except KeyError:
            raise UnknownNameError("joint", joint, self.joint_names) from None

    def v_index(self, joint: str) -> int:
        """Index of ``joint`` in v (and in q̈, and in the QP's acceleration variable)."""
        try:
            return self._v_index[joint]
        except KeyError:
            raise UnknownNameError("joint", joint, self.joint_names) from None

    def frame_id(self, name: str) -> int:
        """pinocchio frame index of a surface, body or joint frame."""
        fid = self._frame_ids.get(name)
        if fid is None:
            if not self.model.existFrame(name):
                options = [f.name for f in self.model.frames]
                raise UnknownNameError("frame", name, options)
            fid = self._frame_ids[name] = int(self.model.getFrameId(name))
        return fid

    def has_frame(self, name: str) -> bool:
        return bool(self.model.existFrame(name))

    # ---- per-tick update -----------------------------------------------------------------
    def update(self, q: Array, v: Array) -> None:
        """Recompute every kinematic quantity for ``(q, v)``; call once per tick."""
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        if q.shape != (self.nq,) or v.shape != (self.nv,):
            raise RobotModuleError(f"update: expected q ({self.nq},) and v ({self.nv},), got {q.shape} and {v.shape}")
        self.q = q.copy()
        self.v = v.copy()
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, self.q, self.v, self._zero_a)
        pin.computeJointJacobians(model, data)
        pin.updateFramePlacements(model, data)
        pin.centerOfMass(model, data, pin.KinematicLevel.ACCELERATION, False)
        self._com_jacobian = pin.jacobianCenterOfMass(model, data, False).copy()
        self._poses: dict[int, tuple[Array, Array]] = {}
        self._velocities: dict[int, tuple[Array, Array]] = {}
        self._jacobians: dict[int, Array] = {}
        self._jdot_v: dict[int, Array] = {}
        self._mass_matrix: Array | None = None
        self._nle: Array | None = None
        self._coriolis: Array | None = None
        self._base_rotation: Array | None = None
        self.tick += 1

    # ---- frames --------------------------------------------------------------------------
    def base_rotation(self) -> Array:
        """R world <- free-flyer base from q's quaternion (computed once per tick, a copy returned)."""
        if self._base_rotation is None:
            self._base_rotation = pin.Quaternion(self.q[3:7]).toRotationMatrix()
        return self._base_rotation.copy()

    def frame_pose(self, name: str) -> tuple[Array, Array]:
        """(R world <- frame, p [m] in world); read from pinocchio once per tick, copies returned."""
        fid = self.frame_id(name)
        pose = self._poses.get(fid)
        if pose is None:
            oMf = self.data.oMf[fid]
            pose = self._poses[fid] = (oMf.rotation.copy(), oMf.translation.copy())
        return pose[0].copy(), pose[1].copy()

    def frame_velocity(self, name: str) -> tuple[Array, Array]:
        """(linear velocity of the frame origin [m/s], angular velocity [rad/s]), world axes (once per tick)."""
        fid = self.frame_id(name)
        vel = self._velocities.get(fid)
        if vel is None:
            motion = pin.getFrameVelocity(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)
            vel = self._velocities[fid] = (motion.linear.copy(), motion.angular.copy())
        return vel[0].copy(), vel[1].copy()

    def frame_jacobian(self, name: str) -> Array:
        """(6, nv) LOCAL_WORLD_ALIGNED jacobian, linear rows first (cached per tick; do not modify)."""
        fid = self.frame_id(name)
        J = self._jacobians.get(fid)
        if J is None:
            J = self._jacobians[fid] = pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)
        return J

    def frame_jdot_v(self, name: str) -> Array:
        """(6,) classical acceleration bias J̇ v of the frame (linear, angular), world axes."""
        fid = self.frame_id(name)
        b = self._jdot_v.get(fid)
        if b is None:
            acc = pin.getFrameClassicalAcceleration(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)
            b = self._jdot_v[fid] = acc.vector.copy()
        return b

    # ---- centre of mass ------------------------------------------------------------------
    def com(self) -> Array:
        """CoM position [m], world."""
        return self.data.com[0].copy()

    def com_velocity(self) -> Array:
        """CoM velocity [m/s], world."""
        return self.data.vcom[0].copy()

    def com_jacobian(self) -> Array:
        """(3, nv) CoM jacobian (do not modify)."""
        return self._com_jacobian

    def com_jdot_v(self) -> Array:
        """(3,) CoM acceleration bias J̇_com v [m/s^2]."""
        return self.data.acom[0].copy()

    def centroidal_momentum(self) -> Array:
        """(6,) centroidal momentum (linear [kg.m/s], angular about the CoM [kg.m^2/s]), world axes."""
        h = pin.computeCentroidalMomentum(self.model, self.data, self.q, self.v)
        return h.vector.copy()

    # ---- dynamics (lazy) -----------------------------------------------------------------
    def mass_matrix(self) -> Array:
        """(nv, nv) joint-space inertia M(q), armature included (cached per tick)."""
        if self._mass_matrix is None:
            self._mass_matrix = pin.crba(self.model, self.data, self.q).copy()
        return self._mass_matrix

    def nonlinear_effects(self) -> Array:
        """(nv,) h(q, v) = C(q, v) v + g(q) [N, N.m] (cached per tick)."""
        if self._nle is None:
            self._nle = pin.nonLinearEffects(self.model, self.data, self.q, self.v).copy()
        return self._nle

    def coriolis_matrix(self) -> Array:
        """(nv, nv) C(q, v) with Ṁ − 2C skew-symmetric (cached per tick)."""
        if self._coriolis is None:
            self._coriolis = pin.computeCoriolisMatrix(self.model, self.data, self.q, self.v).copy()
        return self._coriolis

    # ---- configurations ------------------------------------------------------------------
    def integrate(self, q: Array, v_dt: Array) -> Array:
        """q ⊕ v_dt on the configuration manifold (free-flyer part in the base frame)."""
        return pin.integrate(self.model, q, v_dt)

    def configuration_from(self, joints: Mapping[str, float], base_pose: tuple[Array, Array] | None = None) -> Array:
        """q from joint values by name (absent joints keep half-sitting) and a base pose (R, p).

        Joints the module locks out of the QP are ignored (observations list every joint);
        other unknown names raise. ``base_pose`` None keeps the half-sitting base.
        """
        q = self.half_sitting_q()
        locked = set(self.module.config.locked_joints)
        for name, value in joints.items():
            if name in self._q_index:
                q[self._q_index[name]] = float(value)
            elif name not in locked:
                raise UnknownNameError("joint", name, self.joint_names)
        if base_pose is not None:
            R, p = base_pose
            q[:3] = np.asarray(p, dtype=float)
            q[3:7] = pin.Quaternion(np.asarray(R, dtype=float)).normalized().coeffs()
        return q

    def half_sitting_q(self) -> Array:
        """The module's stance on the QP joints, soles levelled, soles at z = 0, feet centred at x = y = 0.

        The ``level_soles`` surfaces are made flat with the base upright by solving their two
        closest joints (the ankle roll/pitch) with Gauss-Newton on the sole tilt; the base height
        puts the lowest sole at z = 0 (their heights are reported by ``sole_heights`` if they
        differ) and the base xy puts the midpoint of the ``feet`` (else ``level_soles``) at the origin.
        """
        if self._half_sitting is None:
            self._half_sitting = self._compute_half_sitting()
        return self._half_sitting.copy()

    def standing_q(self) -> Array:
        """:meth:`half_sitting_q` with the CoM moved above the feet midpoint, soles kept in place.

        The initial configuration of a run: HalfSitting holds the CoM above the feet, so the
        robot starts there instead of travelling ~2 cm after the first tick. Solved by
        Gauss–Newton on (sole poses fixed, CoM x-y at the feet midpoint) with the smallest
        joint change from the stance.
        """
        if getattr(self, "_standing", None) is None:
            self._standing = self._compute_standing()
        return self._standing.copy()

    def _compute_standing(self) -> Array:
        model, data = self.model, self.model.createData()
        q = self.half_sitting_q()
        feet = list(self.module.config.feet) or list(self.module.config.level_soles)
        if not feet:
            return q
        pin.framesForwardKinematics(model, data, q)
        fids = [self.frame_id(f) for f in feet]
        targets = [data.oMf[f].copy() for f in fids]
        mid = np.mean([t.translation[:2] for t in targets], axis=0)
        for _ in range(30):
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            com = pin.centerOfMass(model, data, q)
            rows = [pin.log6(data.oMf[f].actInv(t)).vector for f, t in zip(fids, targets)]
            jacs = [pin.getFrameJacobian(model, data, f, pin.LOCAL) for f in fids]
            Jc = pin.jacobianCenterOfMass(model, data, q)[:2]
            A = np.vstack([*jacs, Jc])
            b = np.concatenate([*rows, mid - com[:2]])
            if np.linalg.norm(b) < 1e-10:
                break
            dq = np.linalg.pinv(A, rcond=1e-10) @ b  # minimum-norm step: smallest change
            q = pin.integrate(model, q, dq)
        return q

    def half_sitting_posture(self) -> dict[str, float]:
        """The levelled half-sitting stance by QP joint name [rad] (posture-task targets)."""
        q = self.half_sitting_q()
        return {j: float(q[self._q_index[j]]) for j in self.joint_names}

    def _compute_half_sitting(self) -> Array:
        model = self.model
        data = model.createData()
        q = pin.neutral(model)
        stance = self.module.half_sitting
        for name in self.joint_names:
            q[self._q_index[name]] = stance.get(name, 0.0)
        soles = list(self.module.config.level_soles)
        for sole in soles:
            self._level_sole(q, data, sole)
        feet = list(self.module.config.feet) or soles
        if feet:
            pin.framesForwardKinematics(model, data, q)
            positions = np.array([data.oMf[self.frame_id(f)].translation for f in feet])
            sole_z = [data.oMf[self.frame_id(s)].translation[2] for s in soles] or list(positions[:, 2])
            q[0] -= 0.5 * (positions[:, 0].min() + positions[:, 0].max())
            q[1] -= 0.5 * (positions[:, 1].min() + positions[:, 1].max())
            q[2] -= min(sole_z)
        return q

    def _level_sole(self, q: Array, data: pin.Data, sole: str) -> None:
        """Rotate the two joints closest to ``sole`` so its z axis is the world's (in place)."""
        model = self.model
        fid = self.frame_id(sole)
        chain = [j for j in model.supports[model.frames[fid].parentJoint] if j >= 2][-2:]
        if len(chain) < 2:
            raise RobotModuleError(f"level_soles: surface '{sole}' has fewer than two joints to level it")
        cols = [model.joints[j].idx_v for j in chain]
        idx_q = [model.joints[j].idx_q for j in chain]
        for _ in range(20):
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            z = data.oMf[fid].rotation[:, 2]
            axis = np.cross(z, np.array([0.0, 0.0, 1.0]))  # sin(tilt) * rotation axis taking z to e_z
            if np.linalg.norm(axis) < 1e-13:
                break
            tilt = np.arcsin(min(1.0, float(np.linalg.norm(axis)))) * axis / np.linalg.norm(axis)
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[3:, cols]
            dq = np.linalg.lstsq(J[:2], tilt[:2], rcond=None)[0]
            for i, d in zip(idx_q, dq, strict=True):
                q[i] += d

    def sole_heights(self, q: Array | None = None) -> dict[str, float]:
        """World z [m] of each ``level_soles`` surface at ``q`` (default: half-sitting)."""
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, self.half_sitting_q() if q is None else q)
        return {s: float(data.oMf[self.frame_id(s)].translation[2]) for s in self.module.config.level_soles}
