"""The panel's 3D scene: the simulated world, the QP robot's ghost, contact overlays and the
Arrow elements of ``ctl.gui``.

Rendering choice. Measured on JVRC-1 on compliant pads (``tests/gui/step_by_step.yaml``), one
websocket client connected, 2 vCPUs (``benchmarks/bench_panel.py``); per 25 Hz frame, median
(p90), when the panel still drew in the control process (all of it GIL time taken from the
control loop; it now runs in the panel process, :mod:`fsm_balance.gui.child`):

- viser's ``ViserUrdf.update_cfg``: 11.5 ms (16 ms) — yourdfpy FK, then a position and a
  rotation per joint frame. Rejected.
- "FastPoser" on ViserUrdf's joint frames (vectorised joint quaternions, only ``wxyz`` sent, one
  ``server.atomic()``): 1.3 ms (1.8 ms), every frame; pads and tables to be drawn separately.
- mjviser's ``ViserMujocoScene.update_from_arrays``: 2.4 ms (3.9 ms), every frame (two array
  props per mesh group, moved or not). It draws pads and tables for free, but it also sets the
  environment map, mutates the model's ``vis`` settings, and a second scene (the ghost) would
  reuse its node names.
- Chosen, :class:`BodyMeshes`: one node per body of a display copy of the simulator's own
  MuJoCo scene (URDF visual meshes added; same bodies in the same order as the simulator,
  checked), geometry from mjviser's ``merge_geoms``, posed from the body poses the simulator
  computed (copied in the tick). A node is sent only when its body moved more than 0.2 mm /
  0.16°: 0.01 ms for a robot standing on pads, 2.0 ms (3.3 ms) when every body moved (a push).
  What is drawn is what is simulated — robot, moving pads, objects — with no kinematics of its
  own, like mjviser, at FastPoser's cost or less. The ghost (QP robot, off by default) is the
  same class on ``mj_kinematics`` of ``ctl.q``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import mujoco
import numpy as np
import viser

from fsm_balance.gui.snapshot import ContactView, Snapshot
from fsm_balance.sim.scene import VISUAL_GROUP, SceneInfo, qpos_from_pinocchio

FORCE_SCALE = 0.001  # [m/N] length of a force arrow
PUSH_SCALE = 0.002  # [m/N] length of a push arrow
GHOST_COLOR = (90, 160, 255)
GHOST_OPACITY = 0.35
MEASURED_COLOR = (230, 60, 40)
COM_COLOR = (250, 220, 0)
SUPPORT_COLOR = (30, 140, 255)
COP_COLOR = (200, 0, 160)
PUSH_COLOR = (255, 40, 40)
POSITION_EPS = 2e-4  # [m] a body that moved less than this since it was last sent is not re-sent
ROTATION_EPS = 1e-6  # 1 - |<q_sent, q>| (about 0.16 degrees)


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of (N, 2) points; collinear points dropped."""
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points, dtype=float).reshape(-1, 2)})
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-12:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-12:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def support_polygon(contacts: Iterable[ContactView]) -> np.ndarray:
    """(K, 2) [m] ground-plane convex hull of the loaded contacts' rectangles (empty when none)."""
    corners = [c.corners_world()[:, :2] for c in contacts if c.loaded]
    if not corners:
        return np.zeros((0, 2))
    return convex_hull_2d(np.vstack(corners))


def _loop_segments(points: np.ndarray) -> np.ndarray:
    """(N, 2, 3) segments closing the polygon ``points`` (N, 3)."""
    return np.stack([points, np.roll(points, -1, axis=0)], axis=1)


class BodyMeshes:
    """Meshes of some MuJoCo bodies, one scene node per body, posed from body poses.

    Geometry comes from the model (``mjviser.conversions.merge_geoms``: mesh and primitive
    geoms, in the body frame, with their colours). A frame sends a node's pose only when the
    body moved by more than :data:`POSITION_EPS` / :data:`ROTATION_EPS` since it was last
    sent, so a robot standing still costs almost nothing.
    """

    def __init__(self, server: viser.ViserServer, model: mujoco.MjModel, root: str, geoms: Iterable[int],
                 color: tuple[int, int, int] | None = None, opacity: float | None = None) -> None:
        from mjviser.conversions import merge_geoms

        self.server = server
        self.root = server.scene.add_frame(root, show_axes=False)
        by_body: dict[int, list[int]] = {}
        for g in geoms:
            by_body.setdefault(int(model.geom_bodyid[g]), []).append(int(g))
        self.bodies = np.array(sorted(by_body), dtype=int)
        self.handles: list[Any] = []
        for b in self.bodies:
            mesh = merge_geoms(model, by_body[int(b)])
            name = f"{root}/{node_name(model.body(int(b)).name or f'body{b}')}"
            if color is None:
                handle = server.scene.add_mesh_trimesh(name, mesh, cast_shadow=False, receive_shadow=False)
            else:
                handle = server.scene.add_mesh_simple(name, mesh.vertices, mesh.faces, color=color, opacity=opacity,
                                                      cast_shadow=False, receive_shadow=False)
            self.handles.append(handle)
        self._sent_pos = np.full((len(self.bodies), 3), np.inf)
        self._sent_quat = np.zeros((len(self.bodies), 4))

    @property
    def visible(self) -> bool:
        return self.root.visible

    @visible.setter
    def visible(self, value: bool) -> None:
        self.root.visible = value

    def update(self, xpos: np.ndarray, xquat: np.ndarray) -> int:
        """Send the bodies that moved (``xpos``/``xquat`` wxyz of all model bodies); returns how many."""
        pos, quat = xpos[self.bodies], xquat[self.bodies]
        moved = (np.linalg.norm(pos - self._sent_pos, axis=1) > POSITION_EPS) | (
            1.0 - np.abs(np.sum(quat * self._sent_quat, axis=1)) > ROTATION_EPS)
        idx = np.flatnonzero(moved)
        if idx.size:
            with self.server.atomic():
                for i in idx:
                    self.handles[i].position = pos[i]
                    self.handles[i].wxyz = quat[i]
            self._sent_pos[idx] = pos[idx]
            self._sent_quat[idx] = quat[idx]
        return int(idx.size)


def node_name(name: str) -> str:
    """A scene-tree-safe node name."""
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in name)


class WorldView:
    """The simulated world: robot visual meshes, objects and pads, the floor as a grid."""

    def __init__(self, server: viser.ViserServer, model: mujoco.MjModel, info: SceneInfo) -> None:
        hidden = {g for g in info.surface_geoms.values() if g >= 0}  # sole/palm collision boxes: the overlays draw them
        robot = set(info.robot_body_ids.tolist())
        geoms = []
        for g in range(model.ngeom):
            if g in hidden or model.geom_rgba[g, 3] <= 0.0:
                continue
            if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
                server.scene.add_grid(f"/world/floor{g}", width=20.0, height=20.0, cell_size=0.1, section_size=1.0,
                                      infinite_grid=True, fade_distance=30.0, position=model.geom_pos[g],
                                      wxyz=model.geom_quat[g], plane_opacity=0.35, shadow_opacity=0.2)
                continue
            if int(model.geom_bodyid[g]) in robot and int(model.geom_group[g]) != VISUAL_GROUP:
                continue
            geoms.append(g)
        self.bodies = BodyMeshes(server, model, "/world", geoms)

    def update(self, snap: Snapshot) -> None:
        self.bodies.update(snap.body_xpos, snap.body_xquat)


class GhostRobot:
    """The QP's control robot as translucent meshes, posed by MuJoCo kinematics of ``ctl.q``."""

    def __init__(self, server: viser.ViserServer, model: mujoco.MjModel, info: SceneInfo) -> None:
        self.model = model
        self.info = info
        self.data = mujoco.MjData(model)
        robot = set(info.robot_body_ids.tolist())
        geoms = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in robot
                 and int(model.geom_group[g]) == VISUAL_GROUP and model.geom_rgba[g, 3] > 0.0]
        self.bodies = BodyMeshes(server, model, "/ghost", geoms, color=GHOST_COLOR, opacity=GHOST_OPACITY)
        self.bodies.visible = False

    @property
    def visible(self) -> bool:
        return self.bodies.visible

    @visible.setter
    def visible(self, value: bool) -> None:
        self.bodies.visible = value

    def update(self, snap: Snapshot) -> None:
        if not self.bodies.visible:
            return
        self.data.qpos[:] = qpos_from_pinocchio(self.model, self.info, snap.q_control)
        mujoco.mj_kinematics(self.model, self.data)
        self.bodies.update(self.data.xpos, self.data.xquat)


class Overlays:
    """Contact forces, CoP, support polygon, CoM and its ground projection, active pushes, and the
    Arrow elements: a force arrow (``force=True``) is drawn like the contact forces, ending at its
    ``origin`` (the point of application) at FORCE_SCALE; another one from ``origin`` along its
    vector [m]."""

    def __init__(self, server: viser.ViserServer, model: mujoco.MjModel, floor_z: float) -> None:
        self.server = server
        self.model = model
        self.ground_z = floor_z
        sc = server.scene
        self.root = sc.add_frame("/overlays", show_axes=False)
        self.com = sc.add_icosphere("/overlays/com", radius=0.03, color=COM_COLOR, cast_shadow=False)
        self.com_ground = sc.add_cylinder("/overlays/com_ground", radius=0.025, height=0.004, color=COM_COLOR,
                                          cast_shadow=False, wxyz=(1.0, 0.0, 0.0, 0.0))
        self.com_line = sc.add_line_segments("/overlays/com_line", np.zeros((1, 2, 3)), colors=COM_COLOR, thickness=0.004)
        self._ground = floor_z
        self._nodes: dict[str, Any] = {}
        self._counts: dict[str, int] = {}
        self._arrows: set[str] = set()  # nodes of the Arrow elements drawn last frame
        self.show_forces = True
        self.show_support = True
        self.show_com = True

    def _set(self, name: str, kind: str, points: np.ndarray, **style: Any) -> None:
        """Create, update or hide the overlay node ``name`` (arrows, segments or points)."""
        n = len(points)
        node = self._nodes.get(name)
        if n == 0:
            if node is not None:
                node.visible = False
            return
        if node is None or self._counts.get(name) != n:
            if node is not None:
                node.remove()
            path = f"/overlays/{name}"
            if kind == "arrows":
                node = self.server.scene.add_arrows(path, points, colors=style["color"], shaft_radius=style.get("shaft", 0.008),
                                                    head_radius=style.get("head", 0.02), head_length=style.get("head_length", 0.04))
            elif kind == "segments":
                node = self.server.scene.add_line_segments(path, points, colors=style["color"], thickness=style.get("width", 0.006))
            else:
                node = self.server.scene.add_point_cloud(path, points, colors=style["color"], point_size=style.get("size", 0.025),
                                                         point_shape="circle")
            self._nodes[name] = node
            self._counts[name] = n
        else:
            node.points = points.astype(np.float32)
            node.visible = True

    def update(self, snap: Snapshot) -> None:
        loaded = [c for c in snap.contacts if c.loaded]
        self._ground = min((float(c.corners_world()[:, 2].min()) for c in loaded), default=self.ground_z)
        with self.server.atomic():
            self._forces(snap)
            self._support(snap)
            self._com(snap)
            self._pushes(snap)
            self._elements(snap)

    def _forces(self, snap: Snapshot) -> None:
        measured, cops = [], []
        if self.show_forces:
            for c in snap.contacts:
                origin = c.cop_world()
                if origin is None:
                    continue
                cops.append(origin)  # arrows end at the CoP: the environment pushes there (not hidden inside the leg)
                measured.append([origin - FORCE_SCALE * (c.rotation @ c.force), origin])
        self._set("force_measured", "arrows", np.array(measured).reshape(-1, 2, 3), color=MEASURED_COLOR, shaft=0.012, head=0.03, head_length=0.05)
        self._set("cop", "points", np.array(cops).reshape(-1, 3), color=COP_COLOR)

    def _support(self, snap: Snapshot) -> None:
        hull = support_polygon(snap.contacts) if self.show_support else np.zeros((0, 2))
        if len(hull) >= 2:
            pts = np.column_stack([hull, np.full(len(hull), self._ground + 0.002)])
            self._set("support", "segments", _loop_segments(pts), color=SUPPORT_COLOR, width=0.008)
        else:
            self._set("support", "segments", np.zeros((0, 2, 3)), color=SUPPORT_COLOR)
        rects = [_loop_segments(c.corners_world() - 0.001 * c.rotation[:, 2]) for c in snap.contacts] if self.show_support else []
        self._set("contact_rects", "segments", np.concatenate(rects) if rects else np.zeros((0, 2, 3)), color=(110, 110, 110), width=0.004)

    def _com(self, snap: Snapshot) -> None:
        for h in (self.com, self.com_ground, self.com_line):
            h.visible = self.show_com
        if not self.show_com:
            return
        ground = np.array([snap.com[0], snap.com[1], self._ground + 0.002])
        self.com.position = snap.com
        self.com_ground.position = ground
        self.com_line.points = np.array([[snap.com, ground]], dtype=np.float32)

    def _pushes(self, snap: Snapshot) -> None:
        arrows = []
        for body, force in snap.pushes:
            b = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
            if b < 0:
                continue
            tip = snap.body_xpos[b]
            arrows.append([tip - PUSH_SCALE * force, tip])
        self._set("pushes", "arrows", np.array(arrows).reshape(-1, 2, 3), color=PUSH_COLOR, shaft=0.015, head=0.04, head_length=0.08)

    def _elements(self, snap: Snapshot) -> None:
        """The Arrow elements of ``ctl.gui`` (force arrows hidden with the contact forces)."""
        drawn = set()
        for el, value in snap.gui.arrows():
            if el.force and not self.show_forces:
                continue
            name = "element_" + node_name("_".join((*el.category, el.name)))
            if el.force:
                points = [[value.origin - FORCE_SCALE * value.vector, value.origin]]
            else:
                points = [[value.origin, value.origin + value.vector]]
            self._set(name, "arrows", np.array(points, dtype=float), color=el.color, shaft=0.006, head=0.02, head_length=0.04)
            drawn.add(name)
        for name in self._arrows - drawn:
            self._set(name, "arrows", np.zeros((0, 2, 3)))
        self._arrows = drawn
