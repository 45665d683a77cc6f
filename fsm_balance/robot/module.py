"""Robot modules: ``robots/<name>/robot.yaml`` (+ optional ``robot.py``) → :class:`RobotModule`.

A robot module is mc_rtc's RobotModule in YAML: where the URDF comes from, the half-sitting
stance, the contact surfaces (frame on a body + rectangle), force sensors, IMU body, servo
gains and the joints held by servos outside the QP. Everything downstream (the pinocchio
model, the PlaCo RobotWrapper, the MuJoCo scene) is built from the one URDF text this module
resolves, so the three never disagree.

An optional ``robot.py`` beside the YAML may define hooks:
- ``urdf_text(module: RobotModule) -> str``: produce the URDF (e.g. rewrite ``package://``);
- ``half_sitting(module: RobotModule) -> dict[str, float]``: e.g. read it from an SRDF.

An ``example_robot_data:`` section (URDF, SRDF and stance by their paths in that package) makes
:mod:`fsm_balance.robot.example_robot_data` provide the hooks a ``robot.py`` does not define.
"""

from __future__ import annotations

import importlib
import importlib.util
import re
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from types import ModuleType

import numpy as np

from fsm_balance.config.strict import NameContext, Vec3, build, check, non_negative
from fsm_balance.config.yaml_io import load_yaml
from fsm_balance.errors import Mark, RobotModuleError, UnknownNameError
from fsm_balance.robot import example_robot_data
from fsm_balance.robot.example_robot_data import ExampleRobotDataConfig


@dataclass(frozen=True)
class PathSource:
    """A file path given directly, or as ``getattr(import_module(python_package), attribute)``."""

    path: str | None = None
    python_package: str | None = None
    attribute: str = "path"

    def __check__(self) -> list[tuple[str, str]]:
        if (self.path is None) == (self.python_package is None):
            return [("path", "give exactly one of 'path' or 'python_package'")]
        return []

    def resolve(self, base: Path) -> Path:
        if self.path is not None:
            p = Path(self.path).expanduser()
            return p if p.is_absolute() else (base / p)
        try:
            mod = importlib.import_module(str(self.python_package))
        except ImportError as exc:
            raise RobotModuleError(
                f"python package '{self.python_package}' is not installed ({exc}); "
                "install the robot's extra (e.g. pip install 'fsm-balance[talos]')"
            ) from None
        return Path(getattr(mod, self.attribute))


@dataclass(frozen=True)
class SurfaceConfig:
    """A contact surface: frame on ``body`` (z = outward normal) and its rectangle.

    ``size: [0, 0]`` is a **point contact** (a quadruped's foot): it transmits a force and no
    moment, so the QP's wrench has zero moment (the CoP rows of a zero rectangle), the MuJoCo
    collision geom is a small sphere, and its CoP is the point itself."""

    body: str
    size: tuple[float, float] = field(metadata=check(non_negative))  # [m] length along x, width along y; [0, 0]: a point
    position: Vec3 = (0.0, 0.0, 0.0)  # [m] in the body frame
    rpy: Vec3 = (0.0, 0.0, 0.0)  # [rad] roll-pitch-yaw of the surface frame in the body frame

    def __check__(self) -> list[tuple[str, str]]:
        if (self.size[0] > 0.0) != (self.size[1] > 0.0):
            return [("size", "give a rectangle (both > 0) or a point ([0, 0])")]
        return []


@dataclass(frozen=True)
class ForceSensorConfig:
    """A 6-axis F/T sensor at a surface frame, on the body owning the surface."""

    surface: str


@dataclass(frozen=True)
class ServoGainConfig:
    kp: float = field(metadata=check(non_negative))  # [N.m/rad]
    kv: float = field(metadata=check(non_negative))  # [N.m.s/rad]


@dataclass(frozen=True)
class ServoConfig:
    """Position-servo gains in MuJoCo (position control mode) and the joints' armature."""

    kp: float = field(default=2000.0, metadata=check(non_negative))  # [N.m/rad]
    kv: float = field(default=40.0, metadata=check(non_negative))  # [N.m.s/rad]
    armature: float = field(default=0.05, metadata=check(non_negative))  # [kg.m^2]
    per_joint: dict[str, ServoGainConfig] = field(default_factory=dict)


@dataclass(frozen=True)
class JointLimitConfig:
    """Overrides of URDF limits for one joint (None keeps the URDF value)."""

    lower: float | None = None  # [rad]
    upper: float | None = None  # [rad]
    velocity: float | None = None  # [rad/s]
    effort: float | None = None  # [N.m]


@dataclass(frozen=True)
class RobotModuleConfig:
    """The schema of ``robot.yaml``."""

    name: str
    surfaces: dict[str, SurfaceConfig]
    urdf: PathSource | None = None
    example_robot_data: ExampleRobotDataConfig | None = None  # the URDF (+ SRDF stance) from that package
    half_sitting: dict[str, float] = field(default_factory=dict)  # [rad]
    package_dirs: dict[str, PathSource] = field(default_factory=dict)
    locked_joints: list[str] = field(default_factory=list)
    level_soles: list[str] = field(default_factory=list)
    force_sensors: dict[str, ForceSensorConfig] = field(default_factory=dict)
    imu_body: str = ""
    torso_body: str = ""
    feet: list[str] = field(default_factory=list)
    servo: ServoConfig = field(default_factory=ServoConfig)
    joint_limits: dict[str, JointLimitConfig] = field(default_factory=dict)
    srdf: PathSource | None = None

    def __check__(self) -> list[tuple[str, str]]:
        if (self.urdf is None) == (self.example_robot_data is None):
            return [("urdf", "give exactly one of 'urdf' or 'example_robot_data'")]
        return []


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    lower: float
    upper: float
    velocity: float
    effort: float
    mimic: str | None


def rpy_to_matrix(rpy: Iterable[float]) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True)
class Surface:
    """A resolved robot surface: placement in its body, rectangle half-extents."""

    name: str
    body: str
    rotation: np.ndarray  # (3,3) body <- surface
    translation: np.ndarray  # (3,) [m] in the body frame
    size: tuple[float, float]  # [m]

    @property
    def point(self) -> bool:
        """A point contact (size [0, 0]): a force, no moment."""
        return self.size == (0.0, 0.0)

    @property
    def half_extents(self) -> tuple[float, float]:
        return (self.size[0] / 2.0, self.size[1] / 2.0)

    def corners(self) -> np.ndarray:
        """(4, 3) rectangle corners in the surface frame (z = 0), counter-clockwise."""
        hx, hy = self.half_extents
        return np.array([[-hx, -hy, 0.0], [hx, -hy, 0.0], [hx, hy, 0.0], [-hx, hy, 0.0]])


class RobotModule:
    """A loaded robot module: its config, its URDF text and the names it defines."""

    def __init__(self, directory: Path, config: RobotModuleConfig, hooks: ModuleType | None) -> None:
        self.directory = directory
        self.config = config
        self.hooks = hooks
        self.name = config.name

    @cached_property
    def urdf_path(self) -> Path:
        if self.config.urdf is None:
            return example_robot_data.urdf_path(self)
        return self.config.urdf.resolve(self.directory)

    @cached_property
    def urdf_text(self) -> str:
        """The full URDF, ``package://`` URIs rewritten to absolute paths."""
        if self.hooks is not None and hasattr(self.hooks, "urdf_text"):
            text = self.hooks.urdf_text(self)
        elif self.config.example_robot_data is not None:
            text = example_robot_data.urdf_text(self)
        else:
            try:
                text = self.urdf_path.read_text()
            except OSError as exc:
                raise RobotModuleError(f"robot '{self.name}': cannot read URDF {self.urdf_path}: {exc}") from None
        for pkg, src in self.config.package_dirs.items():
            text = text.replace(f"package://{pkg}/", str(src.resolve(self.directory)) + "/")
        return text

    @cached_property
    def _tree(self) -> ET.Element:
        try:
            return ET.fromstring(self.urdf_text)
        except ET.ParseError as exc:
            raise RobotModuleError(f"robot '{self.name}': invalid URDF: {exc}") from None

    @cached_property
    def links(self) -> list[str]:
        return [link.get("name", "") for link in self._tree.findall("link")]

    @cached_property
    def root_link(self) -> str:
        """The URDF root link (the free-flyer frame of the QP model)."""
        children = {j.find("child").get("link") for j in self._tree.findall("joint")}  # type: ignore[union-attr]
        roots = [name for name in self.links if name not in children]
        if len(roots) != 1:
            raise RobotModuleError(f"robot '{self.name}': the URDF has {len(roots)} root links {roots}")
        return roots[0]

    @cached_property
    def joints(self) -> dict[str, UrdfJoint]:
        """All URDF joints (including fixed ones), with limits after ``joint_limits`` overrides."""
        out: dict[str, UrdfJoint] = {}
        for j in self._tree.findall("joint"):
            lim = j.find("limit")
            mimic = j.find("mimic")
            name = j.get("name", "")
            over = self.config.joint_limits.get(name)

            def pick(attr: str, default: float, _lim: ET.Element | None = lim, _over: JointLimitConfig | None = over) -> float:
                if _over is not None and getattr(_over, attr) is not None:
                    return float(getattr(_over, attr))
                return float(_lim.get(attr, default)) if _lim is not None else default

            out[name] = UrdfJoint(
                name=name,
                type=j.get("type", "fixed"),
                parent=j.find("parent").get("link", ""),  # type: ignore[union-attr]
                child=j.find("child").get("link", ""),  # type: ignore[union-attr]
                lower=pick("lower", -np.inf),
                upper=pick("upper", np.inf),
                velocity=pick("velocity", np.inf),
                effort=pick("effort", np.inf),
                mimic=mimic.get("joint") if mimic is not None else None,
            )
        return out

    @cached_property
    def actuated_joints(self) -> list[str]:
        """Movable joints in URDF order (revolute, continuous, prismatic)."""
        return [n for n, j in self.joints.items() if j.type in ("revolute", "continuous", "prismatic")]

    @cached_property
    def qp_joints(self) -> list[str]:
        """Movable joints the QP controls: all but the locked ones."""
        locked = set(self.config.locked_joints)
        return [n for n in self.actuated_joints if n not in locked]

    @cached_property
    def half_sitting(self) -> dict[str, float]:
        """The stance for every movable joint [rad] (joints not listed default to 0)."""
        stance = dict(self.config.half_sitting)
        if self.hooks is not None and hasattr(self.hooks, "half_sitting"):
            stance = {**self.hooks.half_sitting(self), **stance}
        elif self.config.example_robot_data is not None:
            stance = {**example_robot_data.half_sitting(self), **stance}
        return {j: float(stance.get(j, 0.0)) for j in self.actuated_joints}

    @cached_property
    def surfaces(self) -> dict[str, Surface]:
        return {
            name: Surface(
                name=name,
                body=s.body,
                rotation=rpy_to_matrix(s.rpy),
                translation=np.asarray(s.position, dtype=float),
                size=s.size,
            )
            for name, s in self.config.surfaces.items()
        }

    def qp_urdf_text(self) -> str:
        """The URDF with the locked joints turned fixed (at 0) and their mimic tags removed."""
        root = ET.fromstring(self.urdf_text)
        locked = set(self.config.locked_joints)
        for j in root.findall("joint"):
            if j.get("name") in locked:
                j.set("type", "fixed")
                for tag in ("mimic", "limit", "axis", "dynamics", "safety_controller"):
                    for el in j.findall(tag):
                        j.remove(el)
        return ET.tostring(root, encoding="unicode")

    def names(self) -> NameContext:
        """Names configs may refer to: surfaces, bodies, joints, force sensors."""
        return NameContext(
            {
                "surface": list(self.config.surfaces),
                "body": self.links,
                "joint": self.actuated_joints,
                "force_sensor": list(self.config.force_sensors),
            }
        )

    def validate(self, mark: Mark) -> None:
        """Check the YAML against the URDF: every body, joint and surface name exists."""
        links, joints = set(self.links), set(self.actuated_joints)
        for sname, s in self.config.surfaces.items():
            if s.body not in links:
                raise UnknownNameError("body", s.body, links, mark=mark, path=f"surfaces.{sname}.body")
        for fname, fs in self.config.force_sensors.items():
            if fs.surface not in self.config.surfaces:
                raise UnknownNameError("surface", fs.surface, self.config.surfaces, mark=mark, path=f"force_sensors.{fname}")
        for key_name, names in (("locked_joints", self.config.locked_joints), ("half_sitting", self.config.half_sitting),
                                ("servo.per_joint", self.config.servo.per_joint), ("joint_limits", self.config.joint_limits)):
            for j in names:
                if j not in joints:
                    raise UnknownNameError("joint", j, joints, mark=mark, path=key_name)
        for key_name, surfs in (("level_soles", self.config.level_soles), ("feet", self.config.feet)):
            for s in surfs:
                if s not in self.config.surfaces:
                    raise UnknownNameError("surface", s, self.config.surfaces, mark=mark, path=key_name)
        for key_name, body in (("imu_body", self.config.imu_body), ("torso_body", self.config.torso_body)):
            if body and body not in links:
                raise UnknownNameError("body", body, links, mark=mark, path=key_name)


def builtin_robots_dir() -> Path:
    """The repository's ``robots/`` folder (installed as ``fsm_balance.builtin.robots``)."""
    spec = importlib.util.find_spec("fsm_balance.builtin.robots")
    if spec is None or not spec.submodule_search_locations:
        raise RobotModuleError("the built-in robots folder is missing from this installation")
    return Path(list(spec.submodule_search_locations)[0])


def available_robots(search: Iterable[Path] = ()) -> dict[str, Path]:
    """Robot module directories by name, from ``search`` folders then the built-in folder."""
    out: dict[str, Path] = {}
    for folder in [*search, builtin_robots_dir()]:
        if folder.is_dir():
            for sub in sorted(folder.iterdir()):
                if (sub / "robot.yaml").is_file():
                    out.setdefault(sub.name, sub)
    return out


def load_robot_module(name_or_path: str, *, search: Iterable[Path] = (), mark: Mark | None = None) -> RobotModule:
    """Load a robot module by name (``jvrc1``) or by directory path."""
    mark = mark or Mark("<robot>", 0)
    candidate = Path(name_or_path).expanduser()
    if "/" in name_or_path or candidate.is_dir() and (candidate / "robot.yaml").is_file():
        directory = candidate
        if not (directory / "robot.yaml").is_file():
            raise RobotModuleError(f"{mark}: no robot.yaml in {directory}")
    else:
        robots = available_robots(search)
        if name_or_path not in robots:
            raise UnknownNameError("robot", name_or_path, robots, mark=mark, path="robot")
        directory = robots[name_or_path]
    yaml_path = directory / "robot.yaml"
    tree = load_yaml(yaml_path)
    config = build(RobotModuleConfig, tree, mark=tree.mark, path="", ctx=NameContext())
    hooks = _load_hooks(directory, config.name)
    module = RobotModule(directory.resolve(), config, hooks)
    module.validate(tree.mark)
    return module


def _load_hooks(directory: Path, name: str) -> ModuleType | None:
    path = directory / "robot.py"
    if not path.is_file():
        return None
    mod_name = "fsm_balance.plugins.robots." + re.sub(r"\W", "_", name)
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        raise RobotModuleError(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module
    spec.loader.exec_module(module)
    return module
