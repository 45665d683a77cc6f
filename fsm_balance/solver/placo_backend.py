"""The PlaCo backend: the same tasks and contacts solved by ``placo.DynamicsSolver``.

PlaCo's RobotWrapper is built from the same ``qp_urdf_text()`` as :class:`RobotModel` (meshes
stripped, one massless link per surface so the surfaces are frames), its limits and armature are
copied from the robot module, and its state is set from the RobotModel every tick.

Task semantics are ours, not PlaCo's: each task's desired acceleration (stiffness, damping,
feed-forward, error conventions) is computed by the task and fed to a PlaCo task with
kp = kd = 0 as its acceleration target (``ddtarget_world``, ``domega_world``, the joints'
acceleration), which makes the PlaCo task the acceleration objective
``w ‖S R_eᵀ (J q̈ + J̇ v − a_des)‖²``. Rows with different weights (dimWeight, jointWeights) go
to separate PlaCo tasks (PlaCo weights are scalar), selected by an axis mask in the task's row
axes (PlaCo "custom" mask frame). Contacts become hard PlaCo frame tasks masked to the
constrained dofs (surface axes).

How PlaCo's dynamics relate to the native formulation:

- position mode: PlaCo always writes τ = M q̈ + h − Σ Jᵀ f with τ_base = 0. A PuppetContact (a
  free generalized force on every dof) makes that equation non-binding, so the problem is the
  native kinematic QP; torque limits are off. Wrenches/τ are then reported by the facade's
  static distribution, identical for both backends.
- torque mode: contacts are PlaCo planar (unilateral) contacts: f_z ≥ 0, friction
  |f_x|, |f_y| ≤ μ' f_z with μ' = μ/√2 (the native inscribed pyramid), the CoP rectangle (a 1 km
  rectangle when ``cop`` is off), ``weight_forces = weight_moments = force_regularization``,
  ``torque_cost`` as configured, torque limits from the module. ``min_force`` > 0 has no PlaCo
  equivalent (PlaCo uses f_z ≥ 0).
- joint limits: PlaCo's own (velocity limits and position braking with ``qdd_safe``), not the
  thesis' velocity damper: both backends agree only while no joint limit is active.
- regularization: PlaCo's ``problem.regularization`` acts on the variables left after
  eliminating the hard equalities; the native one on ‖q̈‖². Both are O(1e-6).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
import placo
from numpy.typing import NDArray

from fsm_balance.timing import SOLVER_CALL
from fsm_balance.errors import SolverError
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.contacts import Contact
from fsm_balance.solver.limits import LinearConstraint
from fsm_balance.solver.config import ControlMode, SolverConfig
from fsm_balance.solver.task import Task

Array = NDArray[np.float64]

_AXES = "xyz"
_FRAME_BLOCKS = {  # placo_kind -> (PlaCo task kind, first row of the 3-row block)
    "position": (("position", 0),),
    "orientation": (("orientation", 0),),
    "frame": (("position", 0), ("orientation", 3)),
    "com": (("com", 0),),
}


def placo_urdf_text(model: RobotModel) -> str:
    """The QP URDF without meshes, plus one massless fixed link per surface (named like it)."""
    root = ET.fromstring(model.module.qp_urdf_text())
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for name, s in model.module.surfaces.items():
        ET.SubElement(root, "link", name=name)
        joint = ET.SubElement(root, "joint", name=f"{name}__surface", type="fixed")
        ET.SubElement(joint, "parent", link=s.body)
        ET.SubElement(joint, "child", link=name)
        rpy = pin.rpy.matrixToRpy(s.rotation)
        ET.SubElement(
            joint,
            "origin",
            xyz=" ".join(repr(float(x)) for x in s.translation),
            rpy=" ".join(repr(float(x)) for x in rpy),
        )
    return ET.tostring(root, encoding="unicode")


@dataclass
class _Group:
    """One PlaCo task holding the rows of one of our tasks that share a weight."""

    placo_task: Any
    block: str  # "position" | "orientation" | "com" | "joints"
    offset: int  # first row of the block in our task
    rows: list[int]  # rows inside the block (axes, or joint indices)
    weight: float  # relative weight (dimWeight entry)


@dataclass
class _Binding:
    signature: tuple[float, ...]
    groups: list[_Group] = field(default_factory=list)


@dataclass
class _ContactBinding:
    frame_task: Any
    contact: Any = None  # PlaCo Contact6D (torque mode), or an ExternalWrenchContact (measured wrench)
    external: bool = False


class PlacoBackend:
    """PlaCo DynamicsSolver behind the QPSolver facade (see the module docstring)."""

    def __init__(self, model: RobotModel, config: SolverConfig, control_mode: ControlMode, dt: float) -> None:
        self.model = model
        self.config = config
        self.dt = dt
        self.torque_mode = control_mode == "torque"
        limits = config.joint_limits
        robot = placo.RobotWrapper("", placo.Flags.ignore_collisions, placo_urdf_text(model))
        if robot.model.nq != model.nq or list(robot.joint_names()) != model.joint_names:
            raise SolverError("PlaCo's model of the robot does not match the pinocchio model")
        for i, name in enumerate(model.joint_names):
            lo, hi = model.lower_position_limit[i], model.upper_position_limit[i]
            robot.set_joint_limits(name, float(max(lo, -1e10)), float(min(hi, 1e10)))
            robot.set_velocity_limit(name, float(min(limits.velocity_scale * model.velocity_limit[i], 1e10)))
            robot.set_torque_limit(name, float(min(model.effort_limit[i], 1e10)))
            if model.armature > 0.0:
                robot.set_rotor_inertia(name, model.armature)
        self.robot = robot
        solver = placo.DynamicsSolver(robot)
        solver.dt = dt
        solver.enable_joint_limits(limits.enabled)
        solver.enable_velocity_limits(limits.enabled)
        solver.enable_torque_limits(self.torque_mode and config.torque_limits)
        solver.torque_cost = config.torque_cost if self.torque_mode else 0.0
        solver.problem.regularization = 1e-8
        self.solver = solver
        self._puppet = None if self.torque_mode else solver.add_puppet_contact()
        self._tasks: dict[str, _Binding] = {}
        self._contacts: dict[str, _ContactBinding] = {}

    # ---- tasks ---------------------------------------------------------------------------
    def on_add_task(self, task: Task) -> None:
        kind = type(task).placo_kind
        if kind not in (*_FRAME_BLOCKS, "joints"):
            raise SolverError(
                f"task '{task.name}' ({type(task).__name__}) has no PlaCo equivalent; use the native backend"
            )
        self._tasks[task.name] = self._bind(task)

    def on_remove_task(self, task: Task) -> None:
        binding = self._tasks.pop(task.name, None)
        if binding is not None:
            self._unbind(binding)

    def _unbind(self, binding: _Binding) -> None:
        for g in binding.groups:
            self.solver.remove_task(g.placo_task)
        binding.groups.clear()

    def _bind(self, task: Task) -> _Binding:
        """Create the PlaCo tasks of ``task``: one per (block, distinct dimWeight value)."""
        dim_weight = task.dim_weight
        binding = _Binding(signature=tuple(float(x) for x in dim_weight))
        kind = type(task).placo_kind
        if kind == "joints":
            blocks: tuple[tuple[str, int], ...] = (("joints", 0),)
            sizes = [len(task.placo_joints())]
        else:
            blocks = _FRAME_BLOCKS[str(kind)]
            sizes = [3] * len(blocks)
        for (block, offset), size in zip(blocks, sizes, strict=True):
            local = dim_weight[offset : offset + size]
            for value in sorted({float(x) for x in local if x > 0.0}):
                rows = [i for i in range(size) if float(local[i]) == value]
                binding.groups.append(_Group(self._make_task(task, block, rows), block, offset, rows, value))
        return binding

    def _make_task(self, task: Task, block: str, rows: list[int]) -> Any:
        s = self.solver
        if block == "joints":
            pt = s.add_joints_task()
            joints = task.placo_joints()
            pt.set_joints({joints[i]: 0.0 for i in rows})
        elif block == "com":
            pt = s.add_com_task(np.zeros(3))
        elif block == "position":
            pt = s.add_position_task(task.placo_frame(), np.zeros(3))
        else:
            pt = s.add_orientation_task(task.placo_frame(), np.eye(3))
        if block != "joints":
            pt.mask.set_axises("".join(_AXES[i] for i in rows), "custom")
        pt.kp = 0.0
        pt.kd = 0.0
        return pt

    def _update_task(self, task: Task, binding: _Binding) -> None:
        signature = tuple(float(x) for x in task.dim_weight)
        if signature != binding.signature:
            self._unbind(binding)
            binding = self._tasks[task.name] = self._bind(task)
        a_des = task.desired_acceleration()
        if type(task).placo_kind == "joints":
            joints, q, v, m = task.placo_joints(), self.model.q, self.model.v, self.model
            for g in binding.groups:
                g.placo_task.configure(f"{task.name}/joints", "soft", task.weight * g.weight)
                for i in g.rows:  # kp = kd = 0: only the acceleration target counts
                    j = joints[i]
                    g.placo_task.set_joint(j, float(q[m.q_index(j)]), float(v[m.v_index(j)]), float(a_des[i]))
            return
        R_e = task.rows_rotation()
        for g in binding.groups:
            pt = g.placo_task
            pt.configure(f"{task.name}/{g.block}", "soft", task.weight * g.weight)
            pt.mask.R_custom_world = R_e.T
            a_world = R_e @ a_des[g.offset : g.offset + 3]
            if g.block == "orientation":
                pt.domega_world = a_world
            else:
                pt.ddtarget_world = a_world

    # ---- contacts ------------------------------------------------------------------------
    def on_add_contact(self, contact: Contact) -> None:
        s = self.solver
        frame = s.add_frame_task(contact.surface, np.eye(4))
        frame.configure(f"contact/{contact.surface}", "hard", 1.0, 1.0)
        for sub in (frame.position(), frame.orientation()):
            sub.kp = 0.0
            sub.kd = 0.0
        binding = _ContactBinding(frame)
        if self.torque_mode:
            c = self._wrench_contact(frame, contact)
            self._configure_contact(c, contact)
            binding.contact = c
        self._contacts[contact.surface] = binding

    def _wrench_contact(self, frame: Any, contact: Contact) -> Any:
        """A PlaCo unilateral point contact (a force, no moment) for a ``point`` contact, else a planar one."""
        if contact.point:
            return self.solver.add_unilateral_point_contact(frame.position())
        return self.solver.add_planar_contact(frame)

    def _configure_contact(self, c: Any, contact: Contact) -> None:
        c.mu = contact.friction / math.sqrt(2.0)
        if contact.point:  # its friction cone about the surface normal
            c.R_world_surface = self.model.frame_pose(contact.surface)[0]
            c.weight_forces = self.config.force_regularization
            return
        c.length = contact.size[0] if contact.cop else 1e3
        c.width = contact.size[1] if contact.cop else 1e3
        c.weight_forces = self.config.force_regularization
        c.weight_moments = self.config.force_regularization

    def on_remove_contact(self, contact: Contact) -> None:
        binding = self._contacts.pop(contact.surface, None)
        if binding is None:
            return
        if binding.contact is not None:
            self.solver.remove_contact(binding.contact)
        self.solver.remove_task(binding.frame_task)

    def _update_contact(self, contact: Contact, binding: _ContactBinding) -> None:
        """Hard rows S Rᵀ (J q̈ + J̇ v − a_bg) = 0 on the constrained dofs (surface axes)."""
        R = self.model.frame_pose(contact.surface)[0]
        mask = contact.mask
        pos, ori = binding.frame_task.position(), binding.frame_task.orientation()
        pos.mask.set_axises("".join(_AXES[i] for i in range(3) if mask[i]), "custom")
        ori.mask.set_axises("".join(_AXES[i] for i in range(3) if mask[3 + i]), "custom")
        pos.mask.R_custom_world = R.T
        ori.mask.R_custom_world = R.T
        accel = contact.stabilization(self.model)
        pos.ddtarget_world = accel[:3]
        ori.domega_world = accel[3:]
        if self.torque_mode:
            self._sync_wrench_kind(contact, binding)
        if binding.contact is not None and not binding.external:
            self._configure_contact(binding.contact, contact)

    def _sync_wrench_kind(self, contact: Contact, binding: _ContactBinding) -> None:
        """A measured wrench is a PlaCo ExternalWrenchContact (known, local frame), else a planar contact."""
        measured = contact.measured_wrench is not None
        if measured != binding.external:
            if binding.contact is not None:
                self.solver.remove_contact(binding.contact)
            if measured:
                binding.contact = self.solver.add_external_wrench_contact(contact.surface, "local")
            else:
                binding.contact = self._wrench_contact(binding.frame_task, contact)
            binding.external = measured
        if measured:
            binding.contact.w_ext = np.asarray(contact.measured_wrench, dtype=float)

    # ---- solving -------------------------------------------------------------------------
    def solve(
        self, tasks: list[Task], contacts: list[Contact], constraints: Sequence[LinearConstraint] = ()
    ) -> tuple[Array, Array | None, dict[str, Array] | None]:
        if constraints:
            raise SolverError("PlaCo's DynamicsSolver takes no extra linear constraints: use solver.backend: native")
        robot = self.robot
        robot.state.q = self.model.q
        robot.state.qd = self.model.v
        robot.update_kinematics()
        for task in tasks:
            self._update_task(task, self._tasks[task.name])
        for contact in contacts:
            self._update_contact(contact, self._contacts[contact.surface])
        with SOLVER_CALL:  # the raw solver call (the tick's floor, fsm_balance.timing)
            result = self.solver.solve(False)
        if not result.success:
            raise SolverError("PlaCo's DynamicsSolver found no solution")
        qdd = np.array(result.qdd, dtype=float)
        if not self.torque_mode:
            return qdd, None, None
        wrenches = {c.surface: self._surface_wrench(c) for c in contacts}
        return qdd, np.array(result.tau, dtype=float)[6:], wrenches

    def _surface_wrench(self, contact: Contact) -> Array:
        """(6,) the contact's wrench in the surface frame; a PlaCo point contact's is a world force."""
        w = np.array(self._contacts[contact.surface].contact.wrench, dtype=float)
        if w.shape == (3,):
            return np.concatenate([self.model.frame_pose(contact.surface)[0].T @ w, np.zeros(3)])
        return w.reshape(6)
