"""What the panel process needs to build the panel: computed from the controller in the
control process, pickled to the panel process at start and at each ``--watch`` rebuild.

The panel process imports no controller: it gets the display scene (a MuJoCo model: it
pickles), its :class:`~fsm_balance.sim.scene_info.SceneInfo`, the names the folders list and
the default camera view, all plain data.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco

from fsm_balance.gui.camera import CameraView, scene_view
from fsm_balance.gui.host import PanelError
from fsm_balance.sim.scene import build_scene
from fsm_balance.sim.scene_info import SceneInfo

if TYPE_CHECKING:  # the controller imports the whole stack
    from fsm_balance.control.controller import Controller

CAMERA_FOV = math.radians(75.0)  # [rad] vertical field of view of the initial camera (viser's default, set explicitly)


@dataclass(frozen=True)
class PanelSpec:
    """The scene and the folders' static content for one controller."""

    model: mujoco.MjModel  # the display scene: the simulator's bodies, with the URDF visual meshes
    info: SceneInfo
    states: tuple[str, ...]  # the scenario's states first, then the built-in types
    initial: str  # the state the Force transition dropdown starts on
    robot_bodies: tuple[str, ...]  # what the Push folder offers
    default_body: str
    sensors: tuple[str, ...]  # force-sensor surfaces: the plot rows' columns (PlotRows)
    half_extents: dict[str, tuple[float, float]]  # [m] per sensor surface, the CoP plots' limits
    camera: CameraView


def build_display_model(ctl: Controller) -> tuple[mujoco.MjModel, SceneInfo]:
    """The simulator's scene with the URDF visual meshes; body order identical to ``ctl.sim.model``."""
    cfg = dataclasses.replace(ctl.sim.config, visual_meshes=True)
    model, info = build_scene(ctl.module, cfg, ctl.sim.environment, ctl.robot.standing_q())
    sim_model = ctl.sim.model
    if model.nbody != sim_model.nbody or any(model.body(i).name != sim_model.body(i).name for i in range(model.nbody)):
        raise PanelError("the display scene's bodies differ from the simulator's; cannot draw the simulated world")
    return model, info


def build_spec(ctl: Controller) -> PanelSpec:
    """The panel's spec for ``ctl`` (control thread); raises when the scene cannot be drawn."""
    model, info = build_display_model(ctl)
    robot_bodies = tuple(model.body(int(b)).name for b in info.robot_body_ids)
    default_body = next((b for b in (ctl.module.config.torso_body, info.root_body) if b in robot_bodies), robot_bodies[0])
    names = ctl.state_names()
    raw_states = ctl.scenario.config.states
    own = [str(k) for k in raw_states if str(k) in names] if isinstance(raw_states, dict) else []
    states = tuple(own + [n for n in names if n not in own])
    sensors = tuple(fs.surface for fs in ctl.module.config.force_sensors.values())
    sim = ctl.sim
    camera = scene_view(sim.model, sim.data, sim.info.robot_body_ids, sim.info.root_body_id, sim.info.env_geom_ids, CAMERA_FOV)
    return PanelSpec(model=model, info=info, states=states,
                     initial=ctl.scenario.init if ctl.scenario.init in states else states[0],
                     robot_bodies=robot_bodies, default_body=default_body, sensors=sensors,
                     half_extents={s: tuple(ctl.module.surfaces[s].half_extents) for s in sensors if s in ctl.module.surfaces},
                     camera=camera)
