"""The MuJoCo simulator: servos or motors in, pinocchio-ordered observations out.

Conventions (DESIGN.md):
- ``q``/``v`` are in the pinocchio order of the QP model (``module.qp_urdf_text()`` + free-flyer):
  ``q = [base_pos, base_quat xyzw, joints]``, ``v = [base_lin, base_ang, joints]`` with both base
  velocities in the LOCAL base frame. MuJoCo's freejoint qvel has the linear part in the world
  frame and the angular part local; :meth:`Simulator.observe` converts. The base is the URDF root
  link (the freejoint body).
- Wrenches are those the ENVIRONMENT exerts ON the robot at a surface, in the surface frame, about
  the surface origin: ``(force [N], torque [N.m])``. They are derived from the MuJoCo F/T sensor
  (parent force on the sensor body, in the site = surface frame) by subtracting the gravity and
  inertia of the sensor body's subtree (Newton–Euler) and any applied perturbation on it.
- Perturbations: ``xfrc_applied`` — world-frame force at the body's centre of mass (or at a given
  point, adding the moment arm), world-frame torque.
- Physics failures never raise inside :meth:`Simulator.step` (unless asked): divergence
  (``mjWARN_BADQACC``/``BADQPOS``/``BADQVEL``, NaN) restores the last good state and latches
  ``diverged``; a fall latches ``fell``. Both come with a ``status`` message.
"""

from __future__ import annotations

import math
import threading
import time as _time
from dataclasses import dataclass

import mujoco
import numpy as np

from fsm_balance.config.strict import defaults
from fsm_balance.timing import PHYSICS_CALL
from fsm_balance.errors import SimulationError, UnknownNameError
from fsm_balance.robot.module import RobotModule
from fsm_balance.sim.config import EnvironmentConfig, PerturbationConfig, SimulationConfig
from fsm_balance.sim.ft_sensors import SensorCompensation, Wrench, cross_rows
from fsm_balance.sim.scene import build_scene, joint_angles, qpos_from_pinocchio

_DIVERGENCE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
)
CONTACT_FORCE_THRESHOLD = 1e-6  # [N] normal force above which a surface counts as touching
REALTIME_MAX_LAG = 0.1  # [s] realtime mode: further behind wall-clock than this, stop catching up


@dataclass(frozen=True)
class SimHealth:
    """Whether the run can go on: fall / divergence flags and the status message."""

    fell: bool
    diverged: bool
    message: str


@dataclass(frozen=True)
class ImuReading:
    """IMU on ``module.imu_body`` (site at the body origin)."""

    orientation: np.ndarray  # (4,) quaternion xyzw, world <- imu
    angular_velocity: np.ndarray  # (3,) [rad/s] imu frame
    linear_acceleration: np.ndarray  # (3,) [m/s^2] imu frame, specific force (+9.81 up at rest)


@dataclass(frozen=True)
class PadState:
    """A pad's deflection from its rest pose (rest frame axes) and the spring-damper wrench it exerts."""

    displacement: np.ndarray  # (3,) [m] slide x, y, z
    rotation: np.ndarray  # (3,) [rad] hinge x, y, z (intrinsic, in that order)
    velocity: np.ndarray  # (6,) [m/s x3, rad/s x3]
    wrench: np.ndarray  # (6,) [N x3, N.m x3] -(K d + D d'), rest frame
    position: np.ndarray  # (3,) [m] world position of the pad's top-face centre
    rotation_matrix: np.ndarray  # (3, 3) world <- pad


@dataclass(frozen=True)
class PushRecord:
    """One external push, logged when it starts acting (the simulator's ``pushes``, and the
    controller's: the one push record the summary, the panel and the log read)."""

    time: float  # [s]
    body: str
    force: tuple[float, float, float]  # [N] world
    torque: tuple[float, float, float]  # [N.m] world
    duration: float  # [s]
    point: tuple[float, float, float] | None  # [m] body frame; None: CoM
    source: str  # simulator: "scenario" or "push"; controller: "script" or "panel" (or its caller's name)


@dataclass(frozen=True)
class SimState:
    """One observation of the simulated robot (see the module docstring for frames)."""

    time: float  # [s]
    q: np.ndarray  # (nq,) pinocchio order
    v: np.ndarray  # (nv,) pinocchio order, base twist LOCAL
    tau: np.ndarray  # (n_joints,) [N.m] actuator torque on each QP joint, pinocchio order
    wrenches: dict[str, Wrench]  # surface with an F/T sensor -> env-on-robot wrench, surface frame
    base_position: np.ndarray  # (3,) [m] world
    base_rotation: np.ndarray  # (3, 3) world <- base
    base_linear_velocity: np.ndarray  # (3,) [m/s] world
    base_angular_velocity: np.ndarray  # (3,) [rad/s] world
    imu: ImuReading | None
    contact_flags: dict[str, bool]  # robot surface -> touching the environment
    com: np.ndarray  # (3,) [m] ground-truth robot CoM
    com_velocity: np.ndarray  # (3,) [m/s]
    pads: dict[str, PadState]
    fell: bool
    diverged: bool
    status: str


@dataclass
class _Perturbation:
    start: int  # first physics step index it acts on
    end: int  # first step index it no longer acts on
    body_id: int
    body: str
    force: np.ndarray
    torque: np.ndarray
    point: np.ndarray | None
    duration: float
    source: str
    logged: bool = False


@dataclass
class _Snapshot:
    qpos: np.ndarray
    qvel: np.ndarray
    act: np.ndarray
    ctrl: np.ndarray
    qacc_warmstart: np.ndarray
    time: float
    steps: int


class Simulator:
    """MuJoCo physics of one robot in its environment (see the module docstring)."""

    def __init__(
        self,
        module: RobotModule,
        simulation_cfg: SimulationConfig | None,
        environment_cfg: EnvironmentConfig | None,
        perturbations: list[PerturbationConfig] | tuple[PerturbationConfig, ...],
        q0: np.ndarray,
    ) -> None:
        self.module = module
        self.config: SimulationConfig = simulation_cfg if simulation_cfg is not None else defaults(SimulationConfig)
        self.environment: EnvironmentConfig = environment_cfg if environment_cfg is not None else defaults(EnvironmentConfig)
        self.model, self.info = build_scene(module, self.config, self.environment, np.asarray(q0, dtype=float))
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        self._scenario = list(perturbations)
        for i, p in enumerate(self._scenario):
            self._body_id(p.body, f"perturbations[{i}].body")
        self.pushes: list[PushRecord] = []
        self._lock = threading.Lock()
        self._torque_mode = self.config.control_mode == "torque"
        self._sensors = SensorCompensation(self.model, list(self.info.force_sensors.values()))
        self._prepare_indices()
        self.reset(q0)

    # ------------------------------------------------------------------ state in

    def reset(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Place the robot at pinocchio-order ``q`` (and ``v``), servos holding ``q``, pads at rest, t = 0."""
        mujoco.mj_resetData(self.model, self.data)
        info = self.info
        self.data.qpos[:] = qpos_from_pinocchio(self.model, info, q)
        self._preload_floor_pads()
        if v is not None:
            v = np.asarray(v, dtype=float)
            if v.shape != (info.layout.nv,):
                raise SimulationError(f"v must have {info.layout.nv} entries (pinocchio order), got shape {v.shape}")
            a = info.free_dof_adr
            R = self._root_rotation()
            self.data.qvel[a : a + 3] = R @ v[0:3]
            self.data.qvel[a + 3 : a + 6] = v[3:6]
            self.data.qvel[info.pin_dof_adr] = v[info.layout.idx_v]
        self.data.ctrl[:] = 0.0
        self.data.ctrl[info.held_actuator] = info.kp[info.held_actuator] * info.held_reference
        if not self._torque_mode:
            joint_q = self.data.qpos[info.pin_qpos_adr]
            self.data.ctrl[info.pin_actuator] = info.kp[info.pin_actuator] * joint_q
        self._steps = 0
        self._stuck: dict[str, float] = {}  # joint_stuck: QP joint -> the angle [rad] it is held at
        self._warnings = self._warning_counts()
        self._fell = False
        self._diverged = False
        self._status = "running"
        self.pushes = []
        self._perturbations = [self._scheduled(p) for p in self._scenario]
        self._reported: set[int] = set()
        mujoco.mj_forward(self.model, self.data)
        self._stale = False
        self._base_z0 = float(self.data.qpos[info.free_qpos_adr + 2])
        self._base_up0 = self._root_rotation()[2, :].copy()  # world z in the base frame at reset
        self._wall0 = _time.perf_counter()

    def _preload_floor_pads(self) -> None:
        """Deflect the floor pads by the robot's weight (shared equally) and lower the robot as
        much, so a run starts near the loaded equilibrium instead of dropping onto the pads."""
        floor = self.environment.floor
        pads = [p for p in self.info.pads.values() if p.support == "floor"]
        if not pads or not floor.preload:
            return
        weight = self.mass * 9.81 / len(pads)  # [N] per pad
        deflection = min(weight / float(p.stiffness[2]) for p in pads)  # [m] along the pads' z (up)
        for p in pads:
            self.data.qpos[p.qpos_adr[2]] = -weight / float(p.stiffness[2])
        self.data.qpos[self.info.free_qpos_adr + 2] -= deflection

    def set_joint_targets(self, q_ref: np.ndarray, v_ref: np.ndarray | None = None) -> None:
        """Position mode: servo references for the QP joints, a full pinocchio q/v or joints only.

        Each servo applies ``kp (q_ref - q) + kv (v_ref - qdot)`` [N.m] with the module's gains;
        locked joints keep servoing at their half-sitting reference.
        """
        if self._torque_mode:
            raise SimulationError("set_joint_targets() needs control_mode 'position'; use set_joint_torques()")
        lay = self.info.layout
        q_ref = np.asarray(q_ref, dtype=float)
        if q_ref.shape == (lay.nq,):
            joints_q = joint_angles(lay, q_ref)
        elif q_ref.shape == (len(lay.joint_names),):
            joints_q = q_ref
        else:
            raise SimulationError(f"q_ref must have {lay.nq} (full q) or {len(lay.joint_names)} (joints) entries, got {q_ref.shape}")
        joints_v = self._joint_vector(v_ref, "v_ref") if v_ref is not None else np.zeros(len(lay.joint_names))
        if not (np.all(np.isfinite(joints_q)) and np.all(np.isfinite(joints_v))):
            raise SimulationError("set_joint_targets(): non-finite reference")
        self.data.ctrl[self.info.pin_actuator] = self._kp_joint * joints_q + self._kv_joint * joints_v
        self._command_stuck()
        self._stale = True  # actuator forces of the observation follow the new command

    def set_joint_torques(self, tau: np.ndarray) -> None:
        """Torque mode: motor torques [N.m] of the QP joints, (nv,) with the base part ignored, or (n_joints,)."""
        if not self._torque_mode:
            raise SimulationError("set_joint_torques() needs control_mode 'torque'; use set_joint_targets()")
        joints_tau = self._joint_vector(tau, "tau")
        if not np.all(np.isfinite(joints_tau)):
            raise SimulationError("set_joint_torques(): non-finite torque")
        self.data.ctrl[self.info.pin_actuator] = joints_tau
        self._command_stuck()
        self._stale = True

    def hold_joints(self, names: list[str]) -> None:
        """``joint_stuck`` faults: each named QP joint stays where it is now (its servo holds that
        angle, whatever the command) until it is no longer named."""
        lay = self.info.layout
        self._stuck = {n: self._stuck.get(n, float(self.data.qpos[self.info.pin_qpos_adr[lay.joint_names.index(n)]])) for n in names}

    def _command_stuck(self) -> None:
        """Override the command of the stuck joints: the servo's hold of the stuck angle [rad]
        (position mode: the reference; torque mode: the PD torque ``kp (q_s - q) - kv q̇`` [N.m])."""
        info = self.info
        for name, angle in self._stuck.items():
            i = info.layout.joint_names.index(name)
            act = info.pin_actuator[i]
            if self._torque_mode:
                self.data.ctrl[act] = info.kp[act] * (angle - self.data.qpos[info.pin_qpos_adr[i]]) - info.kv[act] * self.data.qvel[info.pin_dof_adr[i]]
            else:
                self.data.ctrl[act] = info.kp[act] * angle

    def push(
        self,
        body: str,
        force: tuple[float, float, float] | np.ndarray,
        torque: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
        duration: float = 0.1,
        point: tuple[float, float, float] | None = None,
    ) -> None:
        """Apply a world-frame force [N] (at the body CoM, or ``point`` in the body frame) and torque [N.m] from now on."""
        bid = self._body_id(body, "push.body")
        if not duration > 0.0:
            raise SimulationError(f"push duration must be > 0 s, got {duration}")
        force, torque = np.asarray(force, dtype=float).reshape(3), np.asarray(torque, dtype=float).reshape(3)
        if not (np.all(np.isfinite(force)) and np.all(np.isfinite(torque))):
            raise SimulationError("push(): non-finite force or torque")
        n = max(1, int(round(duration / self.dt)))
        p = _Perturbation(self._steps, self._steps + n, bid, body, force, torque,
                          None if point is None else np.asarray(point, dtype=float), float(duration), "push")
        with self._lock:  # the panel may push from its own thread
            self._perturbations.append(p)
            self._log_starts()

    # ------------------------------------------------------------------ stepping

    def step(self, n_substeps: int = 1, *, raise_on_error: bool = False) -> None:
        """Advance ``n_substeps`` physics steps; a no-op once diverged. Checks divergence and falls."""
        if self._diverged:
            if raise_on_error:
                raise SimulationError(self._status)
            return
        snap = self._snapshot()
        remaining = int(n_substeps)
        while remaining > 0:
            with self._lock:
                k = self._apply_perturbations(remaining)
            with PHYSICS_CALL:  # the raw physics (the tick's floor, fsm_balance.timing)
                mujoco.mj_step(self.model, self.data, nstep=k)
            self._steps += k
            remaining -= k
            with self._lock:
                self._log_starts()
            if self._check_divergence(snap):
                break
        self._stale = True
        if not self._diverged:
            self._check_fall()
        if self.config.realtime:
            self._pace()
        if raise_on_error and self._diverged:
            raise SimulationError(self._status)

    # ------------------------------------------------------------------ state out

    def observe(self) -> SimState:
        """The current observation (runs ``mj_forward`` so sensors match the current q, v)."""
        self._forward()
        m, d, info = self.model, self.data, self.info
        lay = info.layout
        a, av = info.free_qpos_adr, info.free_dof_adr
        qpos, qvel = d.qpos, d.qvel
        R = self._root_rotation()
        q = np.zeros(lay.nq)
        q[0:3] = qpos[a : a + 3]
        q[3:6] = qpos[a + 4 : a + 7]  # quaternion: MuJoCo wxyz -> pinocchio xyzw
        q[6] = qpos[a + 3]
        q[self._q_single] = qpos[self._qpos_single]
        if self._q_cont.size:
            angles = qpos[self._qpos_cont]
            q[self._q_cont] = np.cos(angles)
            q[self._q_cont + 1] = np.sin(angles)
        v = np.zeros(lay.nv)
        v[0:3] = R.T @ qvel[av : av + 3]
        v[3:6] = qvel[av + 3 : av + 6]
        v[lay.idx_v] = qvel[info.pin_dof_adr]
        mujoco.mj_subtreeVel(m, d)
        root = info.root_body_id
        return SimState(
            time=float(d.time),
            q=q,
            v=v,
            tau=d.qfrc_actuator[info.pin_dof_adr].copy(),
            wrenches=self._sensor_wrenches(),
            base_position=q[0:3].copy(),
            base_rotation=R,
            base_linear_velocity=qvel[av : av + 3].copy(),
            base_angular_velocity=R @ qvel[av + 3 : av + 6],
            imu=self._imu(),
            contact_flags=self.contact_flags(),
            com=d.subtree_com[root].copy(),
            com_velocity=d.subtree_linvel[root].copy(),
            pads=self.pad_states(),
            fell=self._fell,
            diverged=self._diverged,
            status=self._status,
        )

    @property
    def time(self) -> float:
        """[s] simulated time."""
        return float(self.data.time)

    @property
    def fell(self) -> bool:
        return self._fell

    @property
    def diverged(self) -> bool:
        return self._diverged

    @property
    def stopped(self) -> bool:
        """True once the run should stop (fell or diverged)."""
        return self._fell or self._diverged

    @property
    def status(self) -> str:
        return self._status

    def health(self) -> SimHealth:
        """Fall / divergence flags and the status message."""
        return SimHealth(self._fell, self._diverged, self._status)

    @property
    def environment_surfaces(self) -> dict[str, tuple[np.ndarray, np.ndarray, tuple[float, float]]]:
        """Environment contact surfaces ``name -> (R, p, (length, width))`` (see sim.config)."""
        return self.info.env_surfaces

    def due_perturbations(self, time: float) -> list[PerturbationConfig]:
        """Scenario perturbations starting at or before ``time`` [s] not returned yet (for logs; step() applies them)."""
        due = [i for i, p in enumerate(self._scenario) if i not in self._reported and p.at <= time + 0.5 * self.dt]
        self._reported.update(due)
        return [self._scenario[i] for i in due]

    @property
    def mass(self) -> float:
        """[kg] robot mass in MuJoCo (subtree of the root link)."""
        return float(self.model.body_subtreemass[self.info.root_body_id])

    def com(self) -> np.ndarray:
        """(3,) [m] ground-truth robot CoM."""
        self._forward()
        return self.data.subtree_com[self.info.root_body_id].copy()

    def joint_map(self) -> dict[str, dict[str, int]]:
        """Pinocchio joint name -> MuJoCo ``qpos``/``qvel``/``actuator`` index and pinocchio ``q``/``v`` index."""
        lay = self.info.layout
        return {
            name: {
                "q": int(lay.idx_q[i]),
                "v": int(lay.idx_v[i]),
                "qpos": int(self.info.pin_qpos_adr[i]),
                "qvel": int(self.info.pin_dof_adr[i]),
                "actuator": int(self.info.pin_actuator[i]),
            }
            for i, name in enumerate(lay.joint_names)
        }

    def pad_states(self) -> dict[str, PadState]:
        """Deflection and spring wrench of every pad (all pads in one pass)."""
        self._forward()
        d = self.data
        x, xd = d.qpos[self._pad_qpos], d.qvel[self._pad_dof]
        wrench = -(self._pad_stiffness * x + self._pad_damping * xd)
        position, rotation = d.xpos[self._pad_body], d.xmat[self._pad_body].reshape(-1, 3, 3)
        return {
            name: PadState(displacement=x[i, :3], rotation=x[i, 3:], velocity=xd[i], wrench=wrench[i],
                           position=position[i], rotation_matrix=rotation[i])
            for i, name in enumerate(self._pad_names)
        }

    def contact_flags(self) -> dict[str, bool]:
        """Robot surface -> some environment geom pushes on its collision box."""
        self._forward()
        forces = self._contact_normal_forces()
        return {s: forces.get(g, 0.0) > CONTACT_FORCE_THRESHOLD for s, g in self.info.surface_geoms.items()}

    def contact_wrench(self, surface: str) -> Wrench:
        """Ground truth: the sum of MuJoCo contact forces on ``surface``'s box, same convention as the sensors."""
        if surface not in self.info.surface_geoms:
            raise UnknownNameError("surface", surface, self.info.surface_geoms)
        self._forward()
        m, d = self.model, self.data
        geom = self.info.surface_geoms[surface]
        sid = self.info.surface_sites[surface]
        o, Rs = d.site_xpos[sid], d.site_xmat[sid].reshape(3, 3)
        f_tot, t_tot = np.zeros(3), np.zeros(3)
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            if geom not in (c.geom1, c.geom2):
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            frame = c.frame.reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
            f_world, t_world = frame.T @ f6[:3], frame.T @ f6[3:]
            sign = 1.0 if c.geom2 == geom else -1.0  # the force acts on geom2 along +normal
            f_tot += sign * f_world
            t_tot += sign * (t_world + cross_rows(c.pos - o, f_world))
        return Wrench(Rs.T @ f_tot, Rs.T @ t_tot)

    # ------------------------------------------------------------------ internals

    def _pace(self) -> None:
        """Sleep so simulated time tracks wall-clock time; after a pause (caller idle), re-anchor instead of racing."""
        ahead = self._steps * self.dt - (_time.perf_counter() - self._wall0)
        if ahead > 0.0:
            _time.sleep(ahead)
        elif ahead < -REALTIME_MAX_LAG:
            self._wall0 = _time.perf_counter() - self._steps * self.dt

    def _forward(self) -> None:
        if self._stale:
            mujoco.mj_forward(self.model, self.data)
            self._stale = False

    def _root_rotation(self) -> np.ndarray:
        a = self.info.free_qpos_adr
        R = np.zeros(9)
        quat = self.data.qpos[a + 3 : a + 7]
        mujoco.mju_quat2Mat(R, quat / np.linalg.norm(quat))
        return R.reshape(3, 3)

    def _joint_vector(self, x: np.ndarray, what: str) -> np.ndarray:
        lay = self.info.layout
        x = np.asarray(x, dtype=float)
        if x.shape == (lay.nv,):
            return x[lay.idx_v]
        if x.shape == (len(lay.joint_names),):
            return x
        raise SimulationError(f"{what} must have {lay.nv} (full v) or {len(lay.joint_names)} (joints) entries, got {x.shape}")

    def _body_id(self, body: str, path: str) -> int:
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
        if bid < 0:
            names = [self.model.body(b).name for b in range(1, self.model.nbody)]
            raise UnknownNameError("body", body, names, path=path)
        return bid

    def _scheduled(self, p: PerturbationConfig) -> _Perturbation:
        start = int(round(p.at / self.dt))
        return _Perturbation(start, start + max(1, int(round(p.duration / self.dt))), self._body_id(p.body, "body"), p.body,
                             np.asarray(p.force, float), np.asarray(p.torque, float),
                             None if p.point is None else np.asarray(p.point, float), p.duration, "scenario")

    def _apply_perturbations(self, remaining: int) -> int:
        """Write xfrc_applied for the current step; return how many steps it stays valid (<= remaining)."""
        d = self.data
        d.xfrc_applied[:] = 0.0
        now = self._steps
        horizon = remaining
        for p in self._perturbations:
            if p.start <= now < p.end:
                f, t = p.force, p.torque
                if p.point is not None:
                    R = d.xmat[p.body_id].reshape(3, 3)
                    arm = d.xpos[p.body_id] + R @ p.point - d.xipos[p.body_id]
                    t = t + cross_rows(arm, f)
                    horizon = 1  # the moment arm moves with the body: refresh every step
                d.xfrc_applied[p.body_id, :3] += f
                d.xfrc_applied[p.body_id, 3:] += t
                horizon = min(horizon, p.end - now)
            elif p.start > now:
                horizon = min(horizon, p.start - now)
        self._perturbations = [p for p in self._perturbations if p.end > now]
        return max(1, horizon)

    def _log_starts(self) -> None:
        for p in self._perturbations:
            if not p.logged and p.start <= self._steps:
                p.logged = True
                self.pushes.append(PushRecord(
                    time=p.start * self.dt, body=p.body, force=tuple(p.force.tolist()), torque=tuple(p.torque.tolist()),
                    duration=p.duration, point=None if p.point is None else tuple(p.point.tolist()), source=p.source,
                ))

    def _warning_counts(self) -> np.ndarray:
        return self.data.warning.number[self._warning_ids]

    def _snapshot(self) -> _Snapshot:
        d, snap = self.data, self._snap
        snap.qpos[:], snap.qvel[:], snap.act[:], snap.ctrl[:] = d.qpos, d.qvel, d.act, d.ctrl
        snap.qacc_warmstart[:] = d.qacc_warmstart
        snap.time, snap.steps = float(d.time), self._steps
        return snap

    def _check_divergence(self, snap: _Snapshot) -> bool:
        d = self.data
        counts = self._warning_counts()
        new = counts > self._warnings
        finite = bool(np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all())
        if not new.any() and finite:
            return False
        what = ", ".join(w.name for w, n in zip(_DIVERGENCE_WARNINGS, new) if n) or "non-finite state"
        t_bad = float(d.time)
        d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = snap.qpos, snap.qvel, snap.act, snap.ctrl
        d.qacc_warmstart[:] = snap.qacc_warmstart
        d.time = snap.time
        d.xfrc_applied[:] = 0.0
        self._steps = snap.steps
        mujoco.mj_forward(self.model, self.data)
        self._warnings = self._warning_counts()
        self._diverged = True
        self._status = (
            f"diverged: physics became unstable by t = {t_bad:.4f} s ({what}); state restored to t = {snap.time:.4f} s. "
            "Check servo gains, pad stiffness and the timestep."
        )
        return True

    def _check_fall(self) -> None:
        if self._fell:
            return
        fall = self.config.fall
        a = self.info.free_qpos_adr
        z = float(self.data.qpos[a + 2])
        reason = None
        if fall.max_base_drop is not None and self._base_z0 - z > fall.max_base_drop:
            reason = f"base dropped {self._base_z0 - z:.3f} m (> {fall.max_base_drop} m)"
        elif fall.min_base_height is not None and z < fall.min_base_height:
            reason = f"base height {z:.3f} m < {fall.min_base_height} m"
        elif fall.max_tilt is not None:
            tilt = math.acos(min(1.0, max(-1.0, float(self._root_rotation()[2, :] @ self._base_up0))))  # [rad]
            if tilt > fall.max_tilt:
                reason = f"base tilted {tilt:.3f} rad (> {fall.max_tilt} rad)"
        if reason is not None:
            self._fell = True
            self._status = f"fell at t = {self.data.time:.3f} s: {reason}"

    def _contact_normal_forces(self) -> dict[int, float]:
        """Robot geom id -> summed normal force [N] from environment contacts."""
        m, d = self.model, self.data
        out: dict[int, float] = {}
        f6 = self._contact_force
        robot_geoms = self._surface_geom_ids
        for i in range(d.ncon):
            c = d.contact[i]
            g = c.geom1 if c.geom1 in robot_geoms else c.geom2 if c.geom2 in robot_geoms else -1
            if g < 0:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            out[g] = out.get(g, 0.0) + float(f6[0])
        return out

    def _prepare_indices(self) -> None:
        """Index arrays and buffers the per-tick reads and writes reuse (no allocation in the loop)."""
        info, lay = self.info, self.info.layout
        single = lay.nq_joint == 1
        self._q_single, self._qpos_single = lay.idx_q[single], info.pin_qpos_adr[single]
        self._q_cont, self._qpos_cont = lay.idx_q[~single], info.pin_qpos_adr[~single]
        self._kp_joint, self._kv_joint = info.kp[info.pin_actuator], info.kv[info.pin_actuator]
        pads = list(info.pads.values())
        self._pad_names = list(info.pads)
        self._pad_qpos = np.array([p.qpos_adr for p in pads], int).reshape(-1, 6)
        self._pad_dof = np.array([p.dof_adr for p in pads], int).reshape(-1, 6)
        self._pad_stiffness = np.array([p.stiffness for p in pads], float).reshape(-1, 6)
        self._pad_damping = np.array([p.damping for p in pads], float).reshape(-1, 6)
        self._pad_body = np.array([p.body_id for p in pads], int)
        self._surface_geom_ids = frozenset(info.surface_geoms.values())
        self._warning_ids = np.array([int(w) for w in _DIVERGENCE_WARNINGS], int)
        self._contact_force = np.zeros(6)
        d = self.data
        self._snap = _Snapshot(d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.ctrl.copy(), d.qacc_warmstart.copy(), 0.0, 0)

    def _sensor_wrenches(self) -> dict[str, Wrench]:
        """Env-on-robot wrench at each sensor's surface: F/T reading minus the sensor subtree's own
        dynamics (Newton–Euler, fsm_balance.sim.ft_sensors), every sensor in one pass."""
        return self._sensors.wrenches(self.data)

    def _imu(self) -> ImuReading | None:
        imu = self.info.imu
        if imu is None:
            return None
        s = self.data.sensordata
        w, x, y, z = s[imu.quat_adr : imu.quat_adr + 4]
        return ImuReading(
            orientation=np.array([x, y, z, w]),
            angular_velocity=s[imu.gyro_adr : imu.gyro_adr + 3].copy(),
            linear_acceleration=s[imu.acc_adr : imu.acc_adr + 3].copy(),
        )
