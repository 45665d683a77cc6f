"""Load task-type plugin files by path.

A tasks folder holds one file per task type, each exporting ``TASKS = {"<type>": TaskClass}``.
Files are imported by path under unique module names
``fsm_balance.plugins.tasks_<hash of the folder>.<file stem>`` (the scheme of the generic
registry in :mod:`fsm_balance.plugins`), so a folder named ``tasks`` never collides with another
installed ``tasks`` package, and a file already imported under that name (by either loader)
is reused: its classes stay the same objects. Plugin files import only absolute
``fsm_balance.*`` modules.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType

from fsm_balance.errors import PluginError
from fsm_balance.solver.task import Task


def builtin_tasks_dir() -> Path:
    """The repository's ``tasks/`` folder (installed as ``fsm_balance.builtin.tasks``)."""
    spec = importlib.util.find_spec("fsm_balance.builtin.tasks")
    if spec is None or not spec.submodule_search_locations:
        raise PluginError("the built-in tasks folder is missing from this installation")
    return Path(next(iter(spec.submodule_search_locations)))


def _module_name(path: Path) -> str:
    digest = hashlib.sha1(str(path.parent).encode()).hexdigest()[:10]
    package = f"fsm_balance.plugins.tasks_{digest}"
    if package not in sys.modules:
        stub = ModuleType(package)
        stub.__path__ = [str(path.parent)]
        sys.modules[package] = stub
    return f"{package}.{path.stem}"


def load_plugin_file(path: Path) -> ModuleType:
    """Import one plugin file by path (cached by its unique module name)."""
    path = path.resolve()
    name = _module_name(path)
    cached = sys.modules.get(name)
    mtime = path.stat().st_mtime_ns if path.exists() else None
    if cached is not None and Path(getattr(cached, "__file__", "") or "").resolve() == path:
        if getattr(cached, "__plugin_mtime__", mtime) == mtime:  # unchanged since it was imported
            return cached
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise PluginError(f"{path}: cannot be imported as a Python file")
    module = importlib.util.module_from_spec(spec)
    module.__plugin_mtime__ = mtime  # type: ignore[attr-defined]
    sys.modules[name] = module  # dataclasses resolve annotations through sys.modules
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # any import-time error of a plugin is a PluginError
        del sys.modules[name]
        raise PluginError(f"{path}: import failed: {type(exc).__name__}: {exc}") from exc
    return module


def load_task_types(folders: Iterable[Path | str] | None = None) -> dict[str, type[Task]]:
    """Task types by name from ``folders`` (default: the built-in folder), in order.

    Raises PluginError for a file that does not import, lacks ``TASKS``, maps a name to
    something other than a Task subclass, or repeats a type name defined by another file.
    """
    dirs = [builtin_tasks_dir()] if folders is None else [Path(f).expanduser() for f in folders]
    types: dict[str, type[Task]] = {}
    origin: dict[str, Path] = {}
    for folder in dirs:
        if not folder.is_dir():
            raise PluginError(f"tasks folder {folder} does not exist")
        for path in sorted(folder.glob("*.py")):
            if path.name.startswith("_"):
                continue
            module = load_plugin_file(path)
            exported = getattr(module, "TASKS", None)
            if not isinstance(exported, dict):
                raise PluginError(f"{path}: a task file must export TASKS = {{'<type>': TaskClass}}")
            for type_name, cls in exported.items():
                if not isinstance(type_name, str) or not (isinstance(cls, type) and issubclass(cls, Task)):
                    raise PluginError(f"{path}: TASKS['{type_name}'] is not a subclass of fsm_balance.solver.task.Task")
                if type_name in types:
                    raise PluginError(f"{path}: task type '{type_name}' is already defined by {origin[type_name]}")
                types[type_name] = cls
                origin[type_name] = path
    return types
