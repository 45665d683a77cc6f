"""``fsm-balance run CONFIG --watch``: notice when the files a scenario was built from change.

Watched: the scenario file, the robot module's folder when ``robot:`` is a path, and the plugin
folders of ``StatesPaths`` / ``TasksPaths`` (their ``.py`` files). The scenario has no include
mechanism beyond these. Folders are watched rather than files, because editors save by writing a
new file and renaming it over the old one (an inotify watch on the old file would go silent).

:class:`ScenarioWatcher` runs ``watchfiles`` in a thread and only raises a flag; the run loop
(:mod:`fsm_balance.control.runner`) polls :meth:`ScenarioWatcher.take` between ticks, reloads,
and either restarts the run on the new scenario or shows the error on the panel and goes on.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import watchfiles

from fsm_balance.config.loader import Scenario, load_scenario
from fsm_balance.config.yaml_io import MarkedMap
from fsm_balance.errors import FsmBalanceError

DEBOUNCE = 200  # [ms] changes closer than this are one reload (an editor's write + rename + chmod)
PLUGIN_KEYS = ("StatesPaths", "TasksPaths")


@dataclass(frozen=True)
class WatchSet:
    """The files a scenario depends on: single files and folders of plugin files."""

    files: frozenset[Path]
    folders: frozenset[Path]  # every .py / .yaml file inside counts

    def roots(self) -> list[Path]:
        """Directories to hand to the watcher."""
        return sorted({f.parent for f in self.files} | set(self.folders))

    def matches(self, path: Path) -> bool:
        path = path.resolve()
        if path in self.files:
            return True
        return path.suffix in (".py", ".yaml", ".yml") and any(folder in path.parents for folder in self.folders)

    def __or__(self, other: WatchSet) -> WatchSet:
        return WatchSet(self.files | other.files, self.folders | other.folders)


def watch_set(config: Path, scenario: Scenario | None) -> WatchSet:
    """What to watch for ``config``: the file itself and, once it loaded, what it refers to."""
    files = {config.resolve()}
    folders: set[Path] = set()
    if scenario is not None:
        base = config.resolve().parent
        folders |= set(_plugin_folders(scenario.tree, base))
        if "/" in str(scenario.tree.get("robot", "")):
            folders.add(scenario.module.directory)
    return WatchSet(frozenset(files), frozenset(f.resolve() for f in folders if f.is_dir()))


def _plugin_folders(tree: MarkedMap, base: Path) -> Iterable[Path]:
    for key in PLUGIN_KEYS:
        raw = tree.get(key) or []
        for p in [raw] if isinstance(raw, str) else raw if isinstance(raw, list) else []:
            folder = Path(str(p)).expanduser()
            yield folder if folder.is_absolute() else base / folder


class ScenarioWatcher:
    """A background ``watchfiles`` loop over a :class:`WatchSet`; :meth:`take` says whether it fired."""

    def __init__(self, watched: WatchSet) -> None:
        self.watched = watched
        self._changed: set[Path] = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        self._stop.clear()
        watched, stop = self.watched, self._stop
        self._thread = threading.Thread(target=self._run, args=(watched, stop), name="fsm_balance-watch", daemon=True)
        self._thread.start()

    def _run(self, watched: WatchSet, stop: threading.Event) -> None:
        for changes in watchfiles.watch(*watched.roots(), watch_filter=lambda _c, p: watched.matches(Path(p)),
                                        debounce=DEBOUNCE, stop_event=stop, recursive=True, raise_interrupt=False):
            with self._lock:
                self._changed |= {Path(p) for _change, p in changes}

    def take(self) -> set[Path]:
        """The files changed since the last call (empty: nothing to reload)."""
        with self._lock:
            changed, self._changed = self._changed, set()
        return changed

    def follow(self, watched: WatchSet) -> None:
        """Watch ``watched`` from now on (the reloaded scenario may name other plugin folders)."""
        if watched == self.watched:
            return
        self.stop()
        self.watched = watched
        self.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None


class Reloader:
    """The scenario of ``config`` again whenever its files change: :meth:`poll` between ticks."""

    def __init__(self, config: Path, overrides: list[str], scenario: Scenario) -> None:
        self.config, self.overrides = config, list(overrides)
        self.watcher = ScenarioWatcher(watch_set(config, scenario))
        self.watcher.start()

    def poll(self) -> Scenario | ConfigProblem | None:
        """None (nothing changed), the reloaded scenario, or why it does not load (file:line)."""
        if not self.watcher.take():
            return None
        try:
            scenario = load_scenario(self.config, self.overrides)
        except FsmBalanceError as exc:
            self.watcher.follow(self.watcher.watched | watch_set(self.config, None))  # keep watching until it is fixed
            return ConfigProblem(str(exc))
        self.watcher.follow(watch_set(self.config, scenario))
        return scenario

    def stop(self) -> None:
        self.watcher.stop()


@dataclass(frozen=True)
class ConfigProblem:
    """A reload that failed: the loader's message, which starts with file:line."""

    text: str
