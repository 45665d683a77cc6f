"""The panel's default view: a three-quarter view from the side the robot faces that frames the
robot and every object of the scene, with no object between the camera and the robot.

From the simulator's initial state: the robot's points are its body origins, the objects are
the environment's geoms (planes excluded) as world axis-aligned boxes (shrunk by :data:`GRAZE`
for the occlusion test). The camera looks at the
centre of their joint bounding box from :data:`ELEVATION` above the horizon, far enough that the
bounding sphere fits the vertical field of view, shifted sideways so that the scene sits left of
the floating control panel. Candidate azimuths, all in front of the robot, are tried in
:data:`AZIMUTHS` order (front-left and front-right three-quarter views first, then narrower and
wider ones); the first one whose lines of sight to the robot's points cross no object wins, else
the least occluded one (on hand_on_table the table hides the right hand's fingers from every
front view; front-left hides only them, front-right would hide the legs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

ELEVATION = math.radians(22.0)  # [rad] above the horizon
AZIMUTHS = tuple(math.radians(a) for a in (45.0, -45.0, 30.0, -30.0, 60.0, -60.0, 0.0))  # [rad] from the robot's forward axis, + to its left
MARGIN = 1.4  # the bounding sphere's radius, scaled, fits the field of view
ASPECT = 4.0 / 3.0  # width / height assumed for the browser's view (a wider one only shows more)
PANEL_SHIFT = 0.2  # the scene moves this fraction of the view's width to the left: the floating panel covers the right
MIN_RADIUS = 0.5  # [m] a tiny scene still gets a sensible distance
GRAZE = 0.03  # [m] boxes shrink by this for the occlusion test: a line grazing an edge hides nothing


@dataclass(frozen=True)
class CameraView:
    position: tuple[float, float, float]  # [m] world
    look_at: tuple[float, float, float]  # [m] world
    occluded: int  # robot points whose line of sight crosses an object


def object_boxes(model: mujoco.MjModel, data: mujoco.MjData, geom_ids: Sequence[int]) -> list[tuple[np.ndarray, np.ndarray]]:
    """World axis-aligned (min, max) [m] of the given geoms, planes excluded (the floor frames nothing)."""
    boxes = []
    for g in geom_ids:
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            continue
        center, half = model.geom_aabb[g][:3], model.geom_aabb[g][3:]
        R = data.geom_xmat[g].reshape(3, 3)
        world_center = data.geom_xpos[g] + R @ center
        world_half = np.abs(R) @ half
        boxes.append((world_center - world_half, world_center + world_half))
    return boxes


def segment_hits_box(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """True when the segment a→b crosses the box [lo, hi] (slab method)."""
    d = b - a
    t0, t1 = 0.0, 1.0
    for k in range(3):
        if abs(d[k]) < 1e-12:
            if a[k] < lo[k] or a[k] > hi[k]:
                return False
            continue
        u, v = (lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]
        t0, t1 = max(t0, min(u, v)), min(t1, max(u, v))
        if t0 > t1:
            return False
    return True


def default_view(robot_points: np.ndarray, forward: np.ndarray, boxes: list[tuple[np.ndarray, np.ndarray]],
                 fov: float) -> CameraView:
    """The view (module docstring) of ``robot_points`` (N, 3) [m] and ``boxes``; ``forward`` the
    robot's heading (world, horizontal), ``fov`` the vertical field of view [rad]."""
    corners = [robot_points.min(axis=0), robot_points.max(axis=0), *(c for box in boxes for c in box)]
    lo, hi = np.min(corners, axis=0), np.max(corners, axis=0)
    centre = 0.5 * (lo + hi)
    radius = max(MIN_RADIUS, 0.5 * float(np.linalg.norm(hi - lo)))
    distance = MARGIN * radius / math.sin(0.5 * fov)
    heading = math.atan2(float(forward[1]), float(forward[0]))
    # a point inside a box (a foot on its pad) cannot be seen past it anyway: only the others count
    targets = [p for p in robot_points if not any(np.all(p >= b_lo) and np.all(p <= b_hi) for b_lo, b_hi in boxes)]
    cores = [(b_lo + GRAZE, b_hi - GRAZE) for b_lo, b_hi in boxes if np.all(b_hi - b_lo > 2.0 * GRAZE)]
    best: CameraView | None = None
    for azimuth in AZIMUTHS:
        yaw = heading + azimuth
        offset = distance * np.array([math.cos(ELEVATION) * math.cos(yaw), math.cos(ELEVATION) * math.sin(yaw), math.sin(ELEVATION)])
        right = np.array([-math.sin(yaw), math.cos(yaw), 0.0])  # the camera's right (it looks along -offset), horizontal
        shift = PANEL_SHIFT * 2.0 * distance * math.tan(0.5 * fov) * ASPECT * right
        eye = centre + offset + shift
        occluded = sum(any(segment_hits_box(eye, p, c_lo, c_hi) for c_lo, c_hi in cores) for p in targets)
        view = CameraView(tuple(map(float, eye)), tuple(map(float, centre + shift)), int(occluded))  # type: ignore[arg-type]
        if best is None or view.occluded < best.occluded:
            best = view
        if occluded == 0:
            break
    if best is None:
        raise ValueError("no camera azimuth to try (AZIMUTHS is empty)")
    return best


def scene_view(model: mujoco.MjModel, data: mujoco.MjData, robot_body_ids: Sequence[int], root_body_id: int,
               env_geom_ids: Sequence[int], fov: float) -> CameraView:
    """:func:`default_view` of a simulated scene in its current state."""
    points = np.array([data.xpos[int(b)] for b in robot_body_ids], dtype=float)
    forward = data.xmat[root_body_id].reshape(3, 3)[:, 0].copy()
    forward[2] = 0.0
    if np.linalg.norm(forward) < 1e-6:
        forward = np.array([1.0, 0.0, 0.0])
    return default_view(points, forward, object_boxes(model, data, env_geom_ids), fov)
