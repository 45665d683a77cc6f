"""Schemas of the scenario sections ``simulation``, ``environment`` and ``perturbations``.

Frozen dataclasses built strictly by :func:`fsm_balance.config.strict.build`. Everything here is
pure (no MuJoCo): :func:`environment_surfaces` gives the environment's named contact surfaces
from the config alone, so a scenario loader can validate contact names before physics starts.

Units: SI throughout — metres, seconds, newtons, radians. Stiffness/damping given as a
scalar apply to the three axes; as a 3-vector they are per axis of the pad's rest frame
(``[x, y, z]``, z = the pad's outward normal).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from fsm_balance.config.strict import ScalarOrVec3, Vec3, as_vector, check, non_negative, positive, ref
from fsm_balance.robot.module import rpy_to_matrix

Face = Literal["top", "bottom", "front", "back", "left", "right"]

FLOOR_SURFACE = "floor"
FLOOR_SURFACE_SIZE = (100.0, 100.0)  # [m] rectangle reported for the floor surface


def _positive_or_none(value: float | None) -> str | None:
    return None if value is None else positive(value)


# ---------------------------------------------------------------------------------------------
# simulation


@dataclass(frozen=True)
class FallConfig:
    """When the robot counts as fallen (any criterion; None disables a criterion)."""

    max_base_drop: float | None = field(default=0.3, metadata=check(_positive_or_none))  # [m] below its height at reset
    min_base_height: float | None = None  # [m] absolute world z of the base
    max_tilt: float | None = field(default=0.7, metadata=check(_positive_or_none))  # [rad] base z axis vs world z


@dataclass(frozen=True)
class SimulationConfig:
    """The ``simulation`` section: MuJoCo options and the stop criteria."""

    timestep: float = field(default=0.001, metadata=check(positive))  # [s] physics step
    control_mode: Literal["position", "torque"] = "position"
    integrator: Literal["implicitfast", "implicit", "RK4", "Euler"] = "implicitfast"
    fall: FallConfig = field(default_factory=FallConfig)
    realtime: bool = False  # step() sleeps so simulated time does not run ahead of wall-clock time
    torque_limits: bool = True  # clamp each joint's total actuator torque to its URDF effort limit
    visual_meshes: bool = False  # add the URDF visual meshes as display-only geoms (converted .dae -> .stl, cached)
    # [s] MuJoCo solref time constant of robot–environment contacts; None: 2 * timestep (stiff)
    contact_timeconst: float | None = field(default=None, metadata=check(_positive_or_none))
    # MuJoCo's noslip post-processing iterations (mjOption.noslip_iterations): 0 leaves its soft
    # contacts' creep, a slow slip well inside the friction cone (a palm on a padded table walked
    # 26 mm in 15 s at a friction ratio of 0.02-0.05, the soles turned 2 degrees in 30 s)
    noslip_iterations: int = field(default=0, metadata=check(non_negative))

    def __check__(self) -> list[tuple[str, str]]:
        message = self.unstable_timeconst(self.contact_timeconst)
        return [("contact_timeconst", message)] if message else []

    def unstable_timeconst(self, timeconst: float | None, timestep_key: str = "timestep") -> str | None:
        """Why a contact solref time constant [s] is unstable at this physics step (under 2 steps), else None."""
        if timeconst is not None and timeconst < 2.0 * self.timestep:
            return f"must be >= 2 * {timestep_key} ({2.0 * self.timestep:g} s) for a stable contact"
        return None

    @property
    def solref_timeconst(self) -> float:
        """[s] the contact time constant actually used."""
        return self.contact_timeconst if self.contact_timeconst is not None else 2.0 * self.timestep


# ---------------------------------------------------------------------------------------------
# environment


@dataclass(frozen=True)
class PadConfig:
    """A 6-axis compliant pad: a body on 3 slide + 3 hinge springs about its rest frame.

    The rest frame's origin is the pad's top-face centre (z = outward normal); the spring
    torques act about that point.
    """

    linear_stiffness: ScalarOrVec3 = field(metadata=check(positive))  # [N/m]
    linear_damping: ScalarOrVec3 = field(metadata=check(non_negative))  # [N.s/m]
    angular_stiffness: ScalarOrVec3 = field(metadata=check(positive))  # [N.m/rad]
    angular_damping: ScalarOrVec3 = field(metadata=check(non_negative))  # [N.m.s/rad]
    size: tuple[float, float] | None = field(default=None, metadata=check(_positive_or_none))  # [m] x, y extents
    thickness: float = field(default=0.02, metadata=check(positive))  # [m]
    mass: float = field(default=1.0, metadata=check(positive))  # [kg] gravity-compensated
    friction: float | None = field(default=None, metadata=check(_positive_or_none))  # sliding; None: its support's

    def stiffness_damping(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(k_lin, d_lin, k_ang, d_ang), each (3,) per axis of the rest frame."""
        return tuple(  # type: ignore[return-value]
            np.asarray(as_vector(v), dtype=float)
            for v in (self.linear_stiffness, self.linear_damping, self.angular_stiffness, self.angular_damping)
        )


@dataclass(frozen=True)
class FloorConfig:
    """``{type: rigid}`` or ``{type: pads, linear_stiffness, ...}``: one pad under each foot.

    Pads sit at the feet's initial surface poses; the floor plane is lowered by the pad
    thickness, so the pad tops (and the ``floor`` surface) are at z = 0.
    """

    type: Literal["rigid", "pads"] = "rigid"
    linear_stiffness: ScalarOrVec3 | None = field(default=None, metadata=check(positive))  # [N/m]
    linear_damping: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))  # [N.s/m]
    angular_stiffness: ScalarOrVec3 | None = field(default=None, metadata=check(positive))  # [N.m/rad]
    angular_damping: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))  # [N.m.s/rad]
    size: tuple[float, float] | None = field(default=None, metadata=check(_positive_or_none))  # [m] pad x, y
    # [m] pad thickness: the floor plane is this far below the pad tops, so a pad deflecting more
    # than this bottoms out on it (2e4 N/m under half of 62 kg deflects 1.5 cm)
    thickness: float = field(default=0.05, metadata=check(positive))
    mass: float = field(default=1.0, metadata=check(positive))  # [kg] per pad
    friction: float = field(default=1.0, metadata=check(positive))  # sliding friction coefficient
    preload: bool = True  # start with the pads deflected under the robot's weight (shared equally), robot lowered

    _PAD_KEYS = ("linear_stiffness", "linear_damping", "angular_stiffness", "angular_damping")

    def __check__(self) -> list[tuple[str, str]]:
        given = [k for k in self._PAD_KEYS if getattr(self, k) is not None]
        if self.type == "pads":
            missing = [k for k in self._PAD_KEYS if k not in given]
            if missing:
                return [(missing[0], f"floor type 'pads' needs '{missing[0]}'")]
        elif given:
            return [(given[0], f"'{given[0]}' is only valid with floor type 'pads'")]
        return []

    def pad(self) -> PadConfig | None:
        """The per-foot pad, or None for a rigid floor."""
        if self.type != "pads":
            return None
        return PadConfig(
            linear_stiffness=self.linear_stiffness,  # type: ignore[arg-type]
            linear_damping=self.linear_damping,  # type: ignore[arg-type]
            angular_stiffness=self.angular_stiffness,  # type: ignore[arg-type]
            angular_damping=self.angular_damping,  # type: ignore[arg-type]
            size=self.size,
            thickness=self.thickness,
            mass=self.mass,
            friction=self.friction,
        )


@dataclass(frozen=True)
class ObjectConfig:
    """A static box in the world (a table, a wall), optionally with a compliant pad on top.

    ``position`` is the box centre [m], ``rpy`` its orientation [rad] (URDF convention),
    ``size`` its full extents [m] including the pad: with a pad, the top ``pad.thickness`` of
    the box is the pad, so the top face stays where ``size`` puts it. ``surfaces`` names the
    faces exposed as environment surfaces; default ``{<Name>Top: top}``.
    """

    size: Vec3 = field(metadata=check(positive))
    type: Literal["box"] = "box"
    position: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)
    friction: float = field(default=1.0, metadata=check(positive))
    pad: PadConfig | None = None
    surfaces: dict[str, Face] | None = None
    # [s] MuJoCo solref time constant of the contacts with this object and its pad, which then
    # win over the robot's (geom priority); None: simulation.contact_timeconst. A table can be
    # soft enough for a palm to sit flat while the soles stay stiff on their pads.
    contact_timeconst: float | None = field(default=None, metadata=check(positive))

    def __check__(self) -> list[tuple[str, str]]:
        if self.pad is not None and self.pad.thickness >= self.size[2]:
            return [("pad", f"pad thickness {self.pad.thickness} must be below the box height {self.size[2]}")]
        return []


@dataclass(frozen=True)
class EnvironmentConfig:
    """The ``environment`` section: the floor and static objects."""

    floor: FloorConfig = field(default_factory=FloorConfig)
    objects: dict[str, ObjectConfig] = field(default_factory=dict)

    def __check__(self) -> list[tuple[str, str]]:
        seen: dict[str, str] = {FLOOR_SURFACE: "the floor"}
        for oname, obj in self.objects.items():
            if oname == FLOOR_SURFACE:
                return [("objects", f"object name '{oname}' is reserved")]
            for sname in object_surface_faces(oname, obj):
                if sname in seen:
                    return [("objects", f"surface '{sname}' of object '{oname}' is also defined by {seen[sname]}")]
                seen[sname] = f"object '{oname}'"
        return []


# ---------------------------------------------------------------------------------------------
# perturbations


@dataclass(frozen=True)
class PerturbationConfig:
    """An external force/torque on a robot body for ``duration`` seconds from time ``at``.

    Force and torque are in the world frame; the force acts at ``point`` (body frame) or,
    by default, at the body's centre of mass (MuJoCo ``xfrc_applied``).
    """

    at: float = field(metadata=check(non_negative))  # [s] simulated time
    body: str = field(metadata=ref("body"))
    force: Vec3 = (0.0, 0.0, 0.0)  # [N] world frame
    torque: Vec3 = (0.0, 0.0, 0.0)  # [N.m] world frame
    duration: float = field(default=0.1, metadata=check(positive))  # [s]
    point: Vec3 | None = None  # [m] application point in the body frame; None: body CoM


# ---------------------------------------------------------------------------------------------
# environment surfaces (pure)

_FACE_ROTATIONS: dict[str, np.ndarray] = {
    "top": np.eye(3),
    "bottom": rpy_to_matrix((np.pi, 0.0, 0.0)),
    "front": rpy_to_matrix((0.0, np.pi / 2, 0.0)),  # z -> +x
    "back": rpy_to_matrix((0.0, -np.pi / 2, 0.0)),  # z -> -x
    "left": rpy_to_matrix((-np.pi / 2, 0.0, 0.0)),  # z -> +y
    "right": rpy_to_matrix((np.pi / 2, 0.0, 0.0)),  # z -> -y
}


def object_surface_faces(name: str, obj: ObjectConfig) -> dict[str, str]:
    """Surface name -> face of the box, with the default ``{<name>Top: top}``."""
    return dict(obj.surfaces) if obj.surfaces is not None else {f"{name}Top": "top"}


def box_face(size: Vec3, face: str) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
    """(R, p, rectangle) of one face of a box of full extents ``size``, in the box frame."""
    hx, hy, hz = (s / 2.0 for s in size)
    R = _FACE_ROTATIONS[face]
    normal = R[:, 2]
    p = normal * np.array([hx, hy, hz])
    ex, ey = np.abs(R[:, 0]) @ np.array(size), np.abs(R[:, 1]) @ np.array(size)
    return R.copy(), p, (float(ex), float(ey))


def environment_surfaces(env: EnvironmentConfig) -> dict[str, tuple[np.ndarray, np.ndarray, tuple[float, float]]]:
    """Named environment contact surfaces: ``name -> (R world<-surface, p [m], (length, width) [m])``.

    z of each frame is the outward normal. ``floor`` is the plane z = 0 (the pad tops when
    the floor has pads); object faces follow :class:`ObjectConfig`.
    """
    out = {FLOOR_SURFACE: (np.eye(3), np.zeros(3), FLOOR_SURFACE_SIZE)}
    for oname, obj in env.objects.items():
        R_o = rpy_to_matrix(obj.rpy)
        p_o = np.asarray(obj.position, dtype=float)
        for sname, face in object_surface_faces(oname, obj).items():
            R_f, p_f, rect = box_face(obj.size, face)
            out[sname] = (R_o @ R_f, p_o + R_o @ p_f, rect)
    return out
