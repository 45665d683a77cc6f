"""Robot-module hooks for a URDF (+ SRDF) pair of ``example-robot-data``, named in ``robot.yaml``.

``example-robot-data`` (the ``talos`` extra) is a data-only cmeel wheel: no Python module, its
files live under ``<site-packages>/cmeel.prefix/share/example-robot-data``. The share folder is
found from the installed distribution's file list, then from ``cmeel.prefix`` folders on
``sys.path``, then from ``sys.prefix/share`` and ``/opt/openrobots/share`` (conda, robotpkg).

A ``robot.yaml`` with an ``example_robot_data:`` section (:class:`ExampleRobotDataConfig`) and no
``robot.py`` gets this module as its hooks: :func:`urdf_text` reads the URDF with
``package://example-robot-data/`` rewritten to the share folder, :func:`half_sitting` reads the
SRDF's ``stance`` group_state (none without an SRDF: the YAML ``half_sitting`` then gives it).
"""

from __future__ import annotations

import importlib.metadata
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from fsm_balance.errors import RobotModuleError

if TYPE_CHECKING:
    from fsm_balance.robot.module import RobotModule

DISTRIBUTION = "example-robot-data"
INSTALL_HINT = "pip install 'fsm-balance[talos]'"  # the extra that installs example-robot-data


@dataclass(frozen=True)
class ExampleRobotDataConfig:
    """``robot.yaml`` ``example_robot_data:``: files relative to ``share/example-robot-data``."""

    urdf: str  # e.g. robots/g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf
    srdf: str = ""  # e.g. robots/talos_data/srdf/talos.srdf ("" when the package has none)
    stance: str = ""  # the SRDF group_state holding the standing posture, e.g. half_sitting

    def __check__(self) -> list[tuple[str, str]]:
        if self.stance and not self.srdf:
            return [("stance", "a stance (SRDF group_state) needs 'srdf'")]
        return []

    @property
    def files(self) -> tuple[str, ...]:
        return tuple(f for f in (self.urdf, self.srdf) if f)


def candidates() -> list[Path]:
    """Folders that may be ``share/example-robot-data``, most specific first."""
    out: list[Path] = []
    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        dist = None
    if dist is not None:
        share = f"share/{DISTRIBUTION}"
        for f in dist.files or ():
            posix = f.as_posix()
            if f"{share}/" in posix:  # e.g. cmeel.prefix/share/example-robot-data/robots/...
                out.append(Path(str(dist.locate_file(posix[: posix.index(share) + len(share)]))))
                break
    for entry in sys.path:
        out.append(Path(entry) / "cmeel.prefix" / "share" / DISTRIBUTION)
    out += [Path(sys.prefix) / "share" / DISTRIBUTION, Path("/opt/openrobots/share") / DISTRIBUTION]
    return out


def find_share_dir(files: Iterable[str], robot: str) -> Path:
    """The first :func:`candidates` folder holding every one of ``files``; RobotModuleError if none."""
    files = tuple(files)
    for folder in candidates():
        if all((folder / f).is_file() for f in files):
            return folder.resolve()
    raise RobotModuleError(
        f"robot '{robot}' needs the '{DISTRIBUTION}' data ({' and '.join(files)} were not found); "
        f"install it with: {INSTALL_HINT}"
    )


def _config(module: RobotModule) -> ExampleRobotDataConfig:
    cfg = module.config.example_robot_data
    if cfg is None:
        raise RobotModuleError(f"robot '{module.name}': robot.yaml has no 'example_robot_data' section")
    return cfg


def share_dir(module: RobotModule) -> Path:
    """``share/example-robot-data`` holding the module's URDF (and SRDF)."""
    return find_share_dir(_config(module).files, module.name)


def urdf_path(module: RobotModule) -> Path:
    """The module's URDF file in the share folder."""
    return share_dir(module) / _config(module).urdf


def urdf_text(module: RobotModule) -> str:
    """The URDF with ``package://example-robot-data/`` turned into the absolute share folder."""
    root = share_dir(module)
    path = root / _config(module).urdf
    try:
        text = path.read_text()
    except OSError as exc:
        raise RobotModuleError(f"robot '{module.name}': cannot read {path}: {exc}") from None
    return text.replace(f"package://{DISTRIBUTION}/", f"{root}/")


def half_sitting(module: RobotModule) -> dict[str, float]:
    """The SRDF ``stance`` group_state [rad], movable joints only (the root pose is dropped)."""
    cfg = _config(module)
    if not cfg.stance:
        return {}
    path = share_dir(module) / cfg.srdf
    try:
        tree = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotModuleError(f"robot '{module.name}': cannot read {path}: {exc}") from None
    state = next((g for g in tree.findall("group_state") if g.get("name") == cfg.stance), None)
    if state is None:
        raise RobotModuleError(f"robot '{module.name}': {path} has no group_state '{cfg.stance}'")
    movable = set(module.actuated_joints)
    stance: dict[str, float] = {}
    for joint in state.findall("joint"):
        name, value = joint.get("name", ""), joint.get("value", "").split()
        if name in movable and len(value) == 1:
            stance[name] = float(value[0])
    return stance
