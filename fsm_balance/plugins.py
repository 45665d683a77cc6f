"""Plugin folders (mc_rtc's StatesPaths idea): load ``*.py`` files by path into a registry.

A plugin file exports a dict, ``STATES = {"Pause": PauseState}`` or ``TASKS = {"com": ComTask}``.
Files are imported under unique module names (``fsm_balance.plugins.<kind>_<hash>.<stem>``),
never as top-level ``states``/``tasks`` packages, so they cannot collide with other installed
distributions of those names. Later folders override earlier ones (a user folder can replace
a built-in type); the registry remembers where each type came from.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from fsm_balance.errors import PluginError

_CACHE: dict[tuple[str, str], ModuleType] = {}


def builtin_folder(kind: str) -> Path:
    """The repository's ``states/``, ``tasks/`` or ``robots/`` folder as installed."""
    spec = importlib.util.find_spec(f"fsm_balance.builtin.{kind}")
    if spec is None or not spec.submodule_search_locations:
        raise PluginError(f"the built-in {kind} folder is missing from this installation")
    return Path(list(spec.submodule_search_locations)[0])


def _import_file(path: Path, kind: str) -> ModuleType:
    resolved = path.resolve()
    cache_key = (kind, str(resolved))
    if cache_key in _CACHE:
        return _CACHE[cache_key]
    digest = hashlib.sha1(str(resolved.parent).encode()).hexdigest()[:10]
    package = f"fsm_balance.plugins.{kind}_{digest}"
    if package not in sys.modules:
        pkg = ModuleType(package)
        pkg.__path__ = [str(resolved.parent)]
        sys.modules[package] = pkg
    mod_name = f"{package}.{resolved.stem}"
    spec = importlib.util.spec_from_file_location(mod_name, resolved)
    if spec is None or spec.loader is None:
        raise PluginError(f"cannot import plugin file {resolved}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[mod_name]
        tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
        raise PluginError(f"error while importing {kind} plugin {resolved}: {tb}") from exc
    _CACHE[cache_key] = module
    return module


@dataclass
class Registry:
    """Type name → class, with the file each came from."""

    kind: str  # "states" | "tasks"
    export: str  # "STATES" | "TASKS"
    types: dict[str, type] = field(default_factory=dict)
    origins: dict[str, Path] = field(default_factory=dict)

    def load_folder(self, folder: Path) -> None:
        if not folder.is_dir():
            raise PluginError(f"{self.kind} folder does not exist: {folder}")
        for path in sorted(folder.glob("*.py")):
            if path.name.startswith("_"):
                continue
            module = _import_file(path, self.kind)
            exported = getattr(module, self.export, None)
            if exported is None:
                continue
            if not isinstance(exported, dict):
                raise PluginError(f"{path}: {self.export} must be a dict of name -> class")
            for name, cls in exported.items():
                self.types[str(name)] = cls
                self.origins[str(name)] = path

    def get(self, name: str) -> type:
        return self.types[name]

    def __contains__(self, name: object) -> bool:
        return name in self.types

    def names(self) -> list[str]:
        return sorted(self.types)


def load_registry(kind: str, export: str, folders: list[Path], *, include_builtin: bool = True) -> Registry:
    """Built-in folder first (if asked), then ``folders`` in order."""
    reg = Registry(kind, export)
    if include_builtin:
        reg.load_folder(builtin_folder(kind))
    for f in folders:
        reg.load_folder(f)
    return reg


def describe(reg: Registry) -> dict[str, Any]:
    """For ``fsm-balance check``: where each type comes from."""
    return {name: str(reg.origins[name]) for name in reg.names()}
