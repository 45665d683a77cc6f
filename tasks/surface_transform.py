"""``surface_transform``: a robot surface towards a pose given relative to an environment surface.

mc_rtc's SurfaceTransformTask aimed at a surface of an object (a table top, a wall): the target
is the environment surface's frame displaced by an offset expressed in that frame,

    R* = R_env · R(offset_rotation),   p* = p_env + R_env · offset_translation,

so ``offset_translation: [0, 0, 0.05]`` is 5 cm above a table top along its outward normal and
a zero offset is the contact pose (DESIGN.md: a robot surface in contact has the orientation of
the environment surface it touches). Rows, error, Jacobian and J̇·v are the 6-D frame task's
(:class:`fsm_balance.solver.task.FrameTask`): e = (p* − p, log3(R* Rᵀ)) [m, rad], world axes or
the surface's axes with ``expressed_in: local``.

The environment surfaces are the scenario's (``ctl.sim.environment_surfaces``: their rest
poses, so a padded table's target does not follow the pad's deflection). AddContact/RemoveContact
move the offset along the normal with :meth:`SurfaceTransformTask.set_offset` and a feed-forward
velocity (``set_target_velocity``).

YAML::

    type: surface_transform
    surface: RightHand             # a robot surface
    env_surface: TableTop          # an environment surface (objects' `surfaces:`, or floor)
    offset_translation: [0.0, 0.0, 0.05]   # [m] in the env surface frame
    offset_rotation: [0.0, 0.0, 0.0]       # roll, pitch, yaw [rad] in the env surface frame
    weight: 1000.0
    stiffness: 50.0
    completion: {eval: 0.01}       # (MetaTasks) error norm [m, rad]
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from fsm_balance.config.strict import Vec3, ref
from fsm_balance.errors import ConfigError, UnknownNameError
from fsm_balance.fsm.api import Ctl
from fsm_balance.robot.model import RobotModel
from fsm_balance.robot.module import rpy_to_matrix
from fsm_balance.solver.task import Array, FrameTask, FrameTaskConfig, TaskConfig

EnvSurfaces = Mapping[str, tuple[np.ndarray, np.ndarray, tuple[float, float]]]


def environment_surfaces_of(ctl: Ctl) -> EnvSurfaces:
    """The environment surfaces (name → (R world<-surface, p [m], (length, width) [m])) ``ctl`` knows."""
    sim = getattr(ctl, "sim", None)
    surfaces = getattr(sim, "environment_surfaces", None)
    if surfaces is None:
        surfaces = getattr(getattr(ctl, "solver", None), "env_surfaces", None)
    if surfaces is None:
        raise ConfigError("surface_transform needs the scenario's environment surfaces (a controller with a simulator)")
    return surfaces


def env_surface_pose(ctl: Ctl, name: str) -> tuple[Array, Array]:
    """(R world<-surface, p [m]) of environment surface ``name``."""
    surfaces = environment_surfaces_of(ctl)
    if name not in surfaces:
        raise UnknownNameError("env_surface", name, sorted(surfaces), path="env_surface")
    R, p, _size = surfaces[name]
    return np.array(R, dtype=float), np.array(p, dtype=float)


@dataclass(frozen=True, kw_only=True)
class SurfaceTransformConfig(FrameTaskConfig):
    env_surface: str = field(metadata=ref("env_surface"))
    offset_translation: Vec3 = (0.0, 0.0, 0.0)  # [m] in the env surface frame
    offset_rotation: Vec3 = (0.0, 0.0, 0.0)  # roll, pitch, yaw [rad] in the env surface frame

    def __check__(self) -> list[tuple[str, str]]:
        if self.surface is None or self.body is not None:
            return [("surface", "surface_transform moves a robot surface: give 'surface' (not 'body')")]
        return []


class SurfaceTransformTask(FrameTask):
    """6-D pose task of a robot surface relative to an environment surface."""

    Config: ClassVar[type[TaskConfig]] = SurfaceTransformConfig
    placo_kind: ClassVar[str | None] = "frame"
    rows: ClassVar[slice] = slice(0, 6)

    def __init__(self, name: str, config: SurfaceTransformConfig, model: RobotModel, ctl: Ctl = None) -> None:
        super().__init__(name, config, model, ctl)
        self.env_surface = config.env_surface
        self.env_rotation, self.env_position = env_surface_pose(ctl, config.env_surface)
        self.offset_translation: Array = np.array(config.offset_translation, dtype=float)  # [m] env frame
        self.offset_rotation: Array = rpy_to_matrix(config.offset_rotation)  # env <- target
        self._apply_offset()

    def _apply_offset(self) -> None:
        self.set_target_pose(self.env_rotation @ self.offset_rotation, self.env_position + self.env_rotation @ self.offset_translation)

    def set_offset(self, translation: Array | None = None, rotation: Array | None = None) -> None:
        """New offset in the env surface frame: translation [m] (3,), rotation (3, 3) env <- target; None keeps it."""
        if translation is not None:
            self.offset_translation = np.array(translation, dtype=float).reshape(3)
        if rotation is not None:
            self.offset_rotation = np.array(rotation, dtype=float).reshape(3, 3)
        self._apply_offset()

    def offset_of_current_pose(self) -> tuple[Array, Array]:
        """The robot surface's current pose in the env surface frame: (translation [m], rotation env <- surface)."""
        R, p = self.model.frame_pose(self.frame)
        return self.env_rotation.T @ (p - self.env_position), self.env_rotation.T @ R

    @property
    def normal(self) -> Array:
        """The env surface's outward normal (world)."""
        return self.env_rotation[:, 2].copy()

    def reset(self) -> None:
        """mc_rtc's reset(): the offset becomes the surface's current pose, zero target velocity."""
        self.offset_translation, self.offset_rotation = self.offset_of_current_pose()
        self.target_velocity[:] = 0.0
        self.target_acceleration[:] = 0.0
        self._apply_offset()

    def summary(self) -> dict[str, Any]:
        out = super().summary()
        out.update(env_surface=self.env_surface, offset_translation=self.offset_translation.tolist())
        return out


TASKS = {"surface_transform": SurfaceTransformTask}
