"""Talos hooks: locate ``example-robot-data``'s talos_data, rewrite ``package://``, read the SRDF stance.

``example-robot-data`` (the ``talos`` extra) is a data-only cmeel wheel: no Python module, its
files live under ``<site-packages>/cmeel.prefix/share/example-robot-data``. The share folder is
found from the installed distribution's file list, then from ``cmeel.prefix`` folders on
``sys.path``, then from ``sys.prefix/share`` and ``/opt/openrobots/share`` (conda, robotpkg).
"""

from __future__ import annotations

import importlib.metadata
import sys
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

from fsm_balance.errors import RobotModuleError
from fsm_balance.robot.module import RobotModule

DISTRIBUTION = "example-robot-data"
URDF = "robots/talos_data/robots/talos_reduced.urdf"  # relative to the share folder
SRDF = "robots/talos_data/srdf/talos.srdf"
STANCE = "half_sitting"  # SRDF group_state
INSTALL_HINT = "pip install 'fsm-balance[talos]'"


def _candidates() -> list[Path]:
    """Folders that may be ``share/example-robot-data``, most specific first."""
    out: list[Path] = []
    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        dist = None
    if dist is not None:
        for f in dist.files or ():
            if f.as_posix().endswith(URDF):
                out.append(Path(str(dist.locate_file(f))).parents[URDF.count("/")])
                break
    for entry in sys.path:
        out.append(Path(entry) / "cmeel.prefix" / "share" / DISTRIBUTION)
    out += [Path(sys.prefix) / "share" / DISTRIBUTION, Path("/opt/openrobots/share") / DISTRIBUTION]
    return out


@lru_cache(maxsize=1)
def share_dir() -> Path:
    """``share/example-robot-data`` holding the Talos URDF and SRDF; RobotModuleError if missing."""
    for folder in _candidates():
        if (folder / URDF).is_file() and (folder / SRDF).is_file():
            return folder.resolve()
    raise RobotModuleError(
        f"robot 'talos' needs the '{DISTRIBUTION}' data ({URDF} and {SRDF} were not found); "
        f"install it with: {INSTALL_HINT}"
    )


def urdf_text(module: RobotModule) -> str:
    """talos_reduced.urdf with ``package://example-robot-data/`` turned into the absolute share folder."""
    root = share_dir()
    text = (root / URDF).read_text()
    return text.replace(f"package://{DISTRIBUTION}/", f"{root}/")


def half_sitting(module: RobotModule) -> dict[str, float]:
    """The SRDF's ``half_sitting`` group_state [rad], movable joints only (the root pose is dropped)."""
    path = share_dir() / SRDF
    try:
        tree = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotModuleError(f"robot 'talos': cannot read {path}: {exc}") from None
    state = next((g for g in tree.findall("group_state") if g.get("name") == STANCE), None)
    if state is None:
        raise RobotModuleError(f"robot 'talos': {path} has no group_state '{STANCE}'")
    movable = set(module.actuated_joints)
    stance: dict[str, float] = {}
    for joint in state.findall("joint"):
        name, value = joint.get("name", ""), joint.get("value", "").split()
        if name in movable and len(value) == 1:
            stance[name] = float(value[0])
    return stance
