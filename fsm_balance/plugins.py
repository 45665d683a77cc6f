"""Plugin folders (mc_rtc's StatesPaths idea): load ``*.py`` files by path into a registry.

A plugin file exports a dict, ``STATES = {"Pause": PauseState}`` or ``TASKS = {"com": ComTask}``.
Files are imported under unique module names (``fsm_balance.plugins.<kind>_<hash>.<stem>``),
never as top-level ``states``/``tasks`` packages, so they cannot collide with other installed
distributions of those names; a file is reused until it changes on disk. A type name defined
twice is an error naming both files (no silent shadowing).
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


def builtin_folder(kind: str) -> Path:
    """The repository's ``states/``, ``tasks/`` or ``robots/`` folder as installed."""
    spec = importlib.util.find_spec(f"fsm_balance.builtin.{kind}")
    if spec is None or not spec.submodule_search_locations:
        raise PluginError(f"the built-in {kind} folder is missing from this installation")
    return Path(list(spec.submodule_search_locations)[0])


def _module_name(path: Path, kind: str) -> str:
    digest = hashlib.sha1(str(path.parent).encode()).hexdigest()[:10]
    package = f"fsm_balance.plugins.{kind}_{digest}"
    if package not in sys.modules:
        stub = ModuleType(package)
        stub.__path__ = [str(path.parent)]
        sys.modules[package] = stub
    return f"{package}.{path.stem}"


def import_plugin_file(path: Path, kind: str) -> ModuleType:
    """Import one plugin file by path under its unique name; reused until the file changes."""
    path = path.resolve()
    name = _module_name(path, kind)
    mtime = path.stat().st_mtime_ns if path.exists() else None
    cached = sys.modules.get(name)
    if cached is not None and Path(getattr(cached, "__file__", "") or "").resolve() == path:
        if getattr(cached, "__plugin_mtime__", mtime) == mtime:
            return cached
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise PluginError(f"{path}: cannot be imported as a Python file")
    module = importlib.util.module_from_spec(spec)
    module.__plugin_mtime__ = mtime  # type: ignore[attr-defined]
    sys.modules[name] = module  # dataclasses resolve annotations through sys.modules
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # any import-time error of a plugin is a PluginError, at the plugin's own line
        del sys.modules[name]
        tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
        raise PluginError(f"{path}:{_plugin_line(exc, path)}: import failed: {tb}") from exc
    return module


def _plugin_line(exc: BaseException, path: Path) -> int:
    """The line of ``path`` where the import failed: a SyntaxError's own, else the deepest
    traceback frame in that file (0 when the file is not on the traceback)."""
    if isinstance(exc, SyntaxError) and exc.filename and Path(exc.filename).resolve() == path:
        return int(exc.lineno or 0)
    line = 0
    for frame in traceback.extract_tb(exc.__traceback__):
        if Path(frame.filename).resolve() == path:
            line = frame.lineno or 0
    return line


@dataclass
class Registry:
    """Type name → class, with the file each came from."""

    kind: str  # "states" | "tasks"
    export: str  # "STATES" | "TASKS"
    base: type | None = None  # every exported class must derive from it
    types: dict[str, type] = field(default_factory=dict)
    origins: dict[str, Path] = field(default_factory=dict)

    def load_folder(self, folder: Path) -> None:
        """Every ``*.py`` file but ``_*`` must export ``{export} = {name: class}``."""
        if not folder.is_dir():
            raise PluginError(f"{self.kind} folder {folder} does not exist")
        for path in sorted(folder.glob("*.py")):
            if path.name.startswith("_"):
                continue
            module = import_plugin_file(path, self.kind)
            exported = getattr(module, self.export, None)
            if not isinstance(exported, dict):
                raise PluginError(f"{path}: a {self.kind} file must export {self.export} = {{'<type>': Class}}")
            for name, cls in exported.items():
                if not isinstance(name, str) or not isinstance(cls, type) or (self.base is not None and not issubclass(cls, self.base)):
                    base = f"{self.base.__module__}.{self.base.__qualname__}" if self.base is not None else "a class"
                    raise PluginError(f"{path}: {self.export}['{name}'] is not a subclass of {base}")
                if name in self.types and self.types[name] is not cls:
                    raise PluginError(f"{path}: type '{name}' is already defined by {self.origins[name]}")
                self.types[name] = cls
                self.origins[name] = path

    def get(self, name: str) -> type:
        return self.types[name]

    def __contains__(self, name: object) -> bool:
        return name in self.types

    def names(self) -> list[str]:
        return sorted(self.types)


def load_registry(kind: str, export: str, folders: list[Path], *, include_builtin: bool = True, base: type | None = None) -> Registry:
    """Built-in folder first (if asked), then ``folders`` in order."""
    reg = Registry(kind, export, base)
    if include_builtin:
        reg.load_folder(builtin_folder(kind))
    for f in folders:
        reg.load_folder(f)
    return reg


def describe(reg: Registry) -> dict[str, Any]:
    """For ``fsm-balance check``: where each type comes from."""
    return {name: str(reg.origins[name]) for name in reg.names()}
