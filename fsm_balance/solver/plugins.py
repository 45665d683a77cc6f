"""Task-type plugins: the generic plugin registry (:mod:`fsm_balance.plugins`) for ``tasks/``.

A tasks folder holds one file per task type, each exporting ``TASKS = {"<type>": TaskClass}``
(a :class:`~fsm_balance.solver.task.Task` subclass); plugin files import only absolute
``fsm_balance.*`` modules.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from fsm_balance.plugins import builtin_folder, load_registry
from fsm_balance.solver.task import Task


def builtin_tasks_dir() -> Path:
    """The repository's ``tasks/`` folder (installed as ``fsm_balance.builtin.tasks``)."""
    return builtin_folder("tasks")


def load_task_types(folders: Iterable[Path | str] | None = None) -> dict[str, type[Task]]:
    """Task types by name from ``folders`` (default: the built-in folder), in order."""
    dirs = [builtin_tasks_dir()] if folders is None else [Path(f).expanduser() for f in folders]
    return dict(load_registry("tasks", "TASKS", dirs, include_builtin=False, base=Task).types)
