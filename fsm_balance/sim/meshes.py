"""Display meshes for the MuJoCo scene: URDF ``<visual>`` meshes (.dae) converted to .stl in a cache.

MuJoCo reads .stl/.obj but not COLLADA. The scene strips all URDF geometry (physics uses
primitive sole/palm boxes); with ``simulation.visual_meshes`` it adds the visuals back as
display-only geoms (no collision, no mass). Conversion uses trimesh + pycollada, once per
source file version, into ``$FSM_BALANCE_CACHE`` (default ``~/.cache/fsm_balance``)/meshes.
"""

from __future__ import annotations

import hashlib
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from fsm_balance.errors import RobotModuleError

MUJOCO_MESH_SUFFIXES = (".stl", ".obj", ".msh")


@dataclass(frozen=True)
class Visual:
    """One URDF ``<visual>``: link, origin in the link frame, geometry, colour."""

    link: str
    xyz: tuple[float, float, float]  # [m]
    rpy: tuple[float, float, float]  # [rad]
    kind: str  # "mesh", "box", "cylinder", "sphere"
    mesh: str | None  # file path (package:// already resolved)
    scale: tuple[float, float, float]
    size: tuple[float, ...]  # box: full extents; cylinder: (radius, length); sphere: (radius,)
    rgba: tuple[float, float, float, float]


def cache_dir() -> Path:
    """The mesh cache folder (created on demand)."""
    root = Path(os.environ.get("FSM_BALANCE_CACHE", Path.home() / ".cache" / "fsm_balance"))
    return root / "meshes"


def _floats(text: str | None, default: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split()) if text else default


def parse_visuals(urdf_text: str) -> list[Visual]:
    """All ``<visual>`` elements of a URDF (colours from inline or named ``<material>``)."""
    root = ET.fromstring(urdf_text)
    colours = {}
    for mat in root.findall("material"):
        c = mat.find("color")
        if c is not None:
            colours[mat.get("name", "")] = _floats(c.get("rgba"), (0.7, 0.7, 0.7, 1.0))
    out = []
    for link in root.findall("link"):
        for vis in link.findall("visual"):
            origin = vis.find("origin")
            geom = vis.find("geometry")
            if geom is None or len(geom) == 0:
                continue
            g = geom[0]
            rgba = (0.7, 0.7, 0.7, 1.0)
            mat = vis.find("material")
            if mat is not None:
                c = mat.find("color")
                rgba = _floats(c.get("rgba"), rgba) if c is not None else colours.get(mat.get("name", ""), rgba)
            xyz = _floats(origin.get("xyz") if origin is not None else None, (0.0, 0.0, 0.0))
            rpy = _floats(origin.get("rpy") if origin is not None else None, (0.0, 0.0, 0.0))
            if g.tag == "mesh":
                out.append(Visual(link.get("name", ""), xyz, rpy, "mesh", g.get("filename"),
                                  _floats(g.get("scale"), (1.0, 1.0, 1.0)), (), rgba))  # type: ignore[arg-type]
            elif g.tag == "box":
                out.append(Visual(link.get("name", ""), xyz, rpy, "box", None, (1.0, 1.0, 1.0), _floats(g.get("size"), (0.1,) * 3), rgba))  # type: ignore[arg-type]
            elif g.tag == "cylinder":
                size = (float(g.get("radius", 0.05)), float(g.get("length", 0.1)))
                out.append(Visual(link.get("name", ""), xyz, rpy, "cylinder", None, (1.0, 1.0, 1.0), size, rgba))  # type: ignore[arg-type]
            elif g.tag == "sphere":
                out.append(Visual(link.get("name", ""), xyz, rpy, "sphere", None, (1.0, 1.0, 1.0), (float(g.get("radius", 0.05)),), rgba))  # type: ignore[arg-type]
    return out


def mujoco_mesh_file(source: str, folder: Path | None = None) -> Path:
    """A MuJoCo-readable copy of mesh ``source``: itself if already .stl/.obj, else a cached .stl."""
    src = Path(source.removeprefix("file://"))
    if not src.is_file():
        raise RobotModuleError(f"mesh file not found: {src}")
    if src.suffix.lower() in MUJOCO_MESH_SUFFIXES:
        return src
    stat = src.stat()
    digest = hashlib.sha1(f"{src.resolve()}:{stat.st_mtime_ns}:{stat.st_size}".encode()).hexdigest()[:16]
    folder = folder or cache_dir()
    out = folder / f"{src.stem}-{digest}.stl"
    if out.is_file():
        return out
    import trimesh

    try:
        mesh = trimesh.load(str(src), force="mesh")
    except Exception as exc:  # trimesh/pycollada raise many types on bad files
        raise RobotModuleError(f"cannot convert mesh {src}: {exc}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise RobotModuleError(f"mesh {src} has no triangles")
    folder.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_bytes(mesh.export(file_type="stl"))
    tmp.replace(out)  # atomic: parallel builds never read a half-written file
    return out
