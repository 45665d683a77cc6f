"""Contacts of the whole-body QP: kinematic constraint rows and the parameters of the wrench variable.

A :class:`Contact` puts a robot surface on an environment surface. Its ``dof`` vector is
mc_rtc's: six entries ordered ``(rx, ry, rz, x, y, z)`` (angular first, sva style) in the
**surface frame**, 1 = constrained, 0 = free. The constrained rows give the kinematic
constraint ``S Rᵀ J_c q̈ = S Rᵀ (a_bg − J̇_c v)`` where J_c is the surface's LOCAL_WORLD_ALIGNED
Jacobian, Rᵀ rotates both 3-blocks into the surface axes, and ``a_bg`` is the optional Baumgarte
stabilisation ``−damping · (v, ω) + stiffness · e`` towards the contact pose ``(R_c, p_c)``
(e = (p_c − p, log3(R_c Rᵀ)), zero gains by default: pure ``J_c q̈ = −J̇_c v``).

In torque mode every contact also carries a wrench variable f = (force, torque), the wrench
the environment exerts on the robot at the surface origin, in the surface frame (the DESIGN
contract), constrained by its ``friction``, ``min_force`` and (with ``cop``) its rectangle
``size`` (:class:`fsm_balance.solver.limits.ContactWrenchLimit`). Forces act even on ``dof`` = 0
axes: a contact with dof all zeros has no kinematic constraint but still pushes (compliant
contacts whose motion is commanded by acceleration tasks, thesis §3.3.2). A ``point`` contact
(a quadruped's foot) never constrains its rotation (dof rx, ry, rz forced to 0: a point holds a
position, and a 3-joint leg could not also hold the foot's orientation) and exerts no moment. A contact given a ``measured_wrench`` has no
wrench variable: the measured wrench enters the floating-base equation as a known external
force (eq. 3.16's F_B from the F/T sensors), which is what a compliant contact really applies.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from fsm_balance.errors import SolverError

if TYPE_CHECKING:
    from fsm_balance.robot.model import RobotModel

Array = NDArray[np.float64]


def _binary_dof(value: tuple[float, ...]) -> str | None:
    return None if all(v in (0.0, 1.0) for v in value) else "entries must be 0 (free) or 1 (constrained)"


@dataclass
class Contact:
    """A robot surface in contact with an environment surface (see the module docstring)."""

    surface: str  # robot surface (pinocchio frame of the same name)
    env_surface: str = "Ground"
    rotation: Array = field(default_factory=lambda: np.eye(3))  # world <- contact frame
    position: Array = field(default_factory=lambda: np.zeros(3))  # [m] world
    size: tuple[float, float] = (0.0, 0.0)  # [m] CoP rectangle (length along x, width along y)
    dof: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)  # mc_rtc order (rx, ry, rz, x, y, z)
    friction: float = 0.7  # Coulomb μ
    min_force: float = 0.0  # [N]
    cop: bool = True
    stiffness: float = 0.0  # [1/s^2]
    damping: float = 0.0  # [1/s]
    measured_wrench: Array | None = None  # (6,) torque mode: known wrench (surface frame) instead of a variable
    point: bool = False  # a point contact: rotation never constrained, zero moment (wrench cone of a zero rectangle)

    def __post_init__(self) -> None:
        if len(self.dof) != 6 or _binary_dof(tuple(float(d) for d in self.dof)):
            raise SolverError(f"contact '{self.surface}': dof must be six 0/1 entries (rx, ry, rz, x, y, z)")
        if not self.friction > 0.0:
            raise SolverError(f"contact '{self.surface}': friction must be > 0")
        if self.point:
            self.dof = (0.0, 0.0, 0.0, *self.dof[3:])
        d = np.asarray(self.dof, dtype=float)
        self._mask = np.concatenate([d[3:], d[:3]]) > 0.5  # rows (x, y, z, rx, ry, rz)
        self._local_tick: tuple[int, int] = (0, -1)
        self._local_J = np.zeros((6, 0))

    @classmethod
    def at_current_pose(cls, model: RobotModel, surface: str, **kwargs: object) -> Contact:
        """A contact holding ``surface`` where it is now, rectangle from the robot module; a point
        surface (size [0, 0]) makes a ``point`` contact."""
        R, p = model.frame_pose(surface)
        kwargs.setdefault("size", model.module.surfaces[surface].size)
        if model.module.surfaces[surface].point:
            kwargs["point"] = True
        return cls(surface=surface, rotation=R, position=p, **kwargs)  # type: ignore[arg-type]

    @property
    def mask(self) -> Array:
        """(6,) bool, constrained rows in (x, y, z, rx, ry, rz) order."""
        return self._mask

    @property
    def n_constrained(self) -> int:
        return int(self._mask.sum())

    def set_dof(self, dof: tuple[float, ...]) -> None:
        self.dof = tuple(float(d) for d in dof)
        self.__post_init__()

    # ---- rows ----------------------------------------------------------------------------
    def local_jacobian(self, model: RobotModel) -> Array:
        """(6, nv) Jacobian of the surface twist in its own axes (LOCAL), linear first (cached per tick)."""
        if self._local_tick != (id(model), model.tick):
            Rt = model.frame_pose(self.surface)[0].T
            J = model.frame_jacobian(self.surface)
            local = np.empty_like(J)
            local[:3] = Rt @ J[:3]
            local[3:] = Rt @ J[3:]
            self._local_J = local
            self._local_tick = (id(model), model.tick)
        return self._local_J

    def stabilization(self, model: RobotModel) -> Array:
        """(6,) Baumgarte acceleration a_bg = stiffness · e − damping · (v, ω), world axes."""
        if self.damping == 0.0 and self.stiffness == 0.0:
            return np.zeros(6)
        R, p = model.frame_pose(self.surface)
        v, w = model.frame_velocity(self.surface)
        e = np.concatenate([self.position - p, pin.log3(self.rotation @ R.T)])
        return self.stiffness * e - self.damping * np.concatenate([v, w])

    def kinematic_rows(self, model: RobotModel) -> tuple[Array, Array]:
        """(A, b) with A q̈ = b on the constrained dofs: S Rᵀ J_c q̈ = S Rᵀ (a_bg − J̇_c v)."""
        Rt = model.frame_pose(self.surface)[0].T
        target = self.stabilization(model) - model.frame_jdot_v(self.surface)
        b = np.concatenate([Rt @ target[:3], Rt @ target[3:]])
        return self.local_jacobian(model)[self._mask], b[self._mask]
