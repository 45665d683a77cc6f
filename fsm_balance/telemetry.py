"""Telemetry that its owner registers and removes: mc_rtc's ``addToLogger`` / ``addToGUI``.

A state, a task or a component adds its log entries to ``ctl.logger`` and its panel elements to
``ctl.gui`` when it starts, under itself as the *source*, and removes them (``remove(source)``)
when it ends; a :class:`~fsm_balance.fsm.state.State` does the removal for its own entries at
teardown, like the tasks it owns. The recorder buffers whatever entries exist, by name; the panel
renders whatever elements exist, in their categories (folders). Nothing under ``fsm_balance/``
needs to know a plugin's signals or knobs.

Threading: getters are called inside the control tick only (the recorder, and the panel's
sampler hook). Setters and callbacks of GUI elements are *not* called by the panel (it draws in a
process of its own): the panel posts them (``ctl.post``) and the next tick applies them, so a
user's action is ordered and logged like a scripted one.

Log entry names are ``/``-separated paths (``stabilizer/dcm/error``); each becomes a rerun entity
(``/<name>``), with one scalar series per component (``labels``), read back as ``/<name>/<label>``
(:mod:`fsm_balance.log.entries`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

Value = float | np.ndarray
Getter = Callable[[], "Value | None"]  # None: no sample this tick (a gap in the log)


class TelemetryError(ValueError):
    """A log entry or GUI element that collides with another source's, or is malformed."""


@dataclass(frozen=True)
class LogEntry:
    """One logged signal: ``size`` scalars a tick [``unit``], named by ``labels``."""

    name: str
    getter: Getter
    unit: str = ""
    labels: tuple[str, ...] = ()  # one per component (series /<name>/<label>); () with size 1: a scalar
    rate: float | None = None  # [Hz] in the run log; None: the log's default (log.rate); math.inf: every tick (fsm_balance/log/rates.py)
    width: int = 0  # components of an unlabelled vector (one multi-series entity); 0: len(labels) or 1

    @property
    def size(self) -> int:
        return self.width or max(1, len(self.labels))

    def sample(self) -> np.ndarray:
        """The current value as ``(size,)`` floats (NaN where the getter has none)."""
        v = self.getter()
        if v is None:
            return np.full(self.size, np.nan)
        a = np.asarray(v, dtype=float).reshape(-1)
        if a.shape[0] != self.size:
            raise TelemetryError(f"log entry '{self.name}' gave {a.shape[0]} values, declared {self.size} ({self.labels})")
        return a


class Logger:
    """The run's log entries, by source (mc_rtc's ``Logger::addLogEntry`` / ``removeLogEntries``)."""

    def __init__(self) -> None:
        self._entries: dict[str, tuple[object, LogEntry]] = {}
        self.version = 0  # bumped whenever the set of entries changes (the recorder re-lays out)

    def add(self, source: object, name: str, getter: Getter, *, unit: str = "", labels: tuple[str, ...] | list[str] = (),
            rate: float | None = None, size: int = 0) -> LogEntry:
        """Log ``getter()`` under ``name``: a scalar, a vector with ``labels`` (x, y, z, ...), or an
        unlabelled vector of ``size`` components. The getter is called on the ticks the log writes
        it, at ``rate`` [Hz] (None: the scenario's ``log.rate``; the report's signals: every tick)."""
        if not name or name.startswith("/") or name.endswith("/"):
            raise TelemetryError(f"log entry name '{name}': a non-empty path like 'stabilizer/dcm/error' (no leading or trailing '/')")
        held = self._entries.get(name)
        if held is not None and held[0] is not source:
            raise TelemetryError(f"log entry '{name}' is already logged by {_who(held[0])}; pick another name or remove it first")
        if labels and size and size != len(labels):
            raise TelemetryError(f"log entry '{name}': size {size} but {len(labels)} labels")
        entry = LogEntry(name, getter, unit, tuple(labels), rate, size if not labels else 0)
        self._entries[name] = (source, entry)
        self.version += 1
        return entry

    def remove(self, source: object) -> int:
        """Remove every entry of ``source``; returns how many went."""
        names = [n for n, (s, _) in self._entries.items() if s is source]
        for n in names:
            del self._entries[n]
        if names:
            self.version += 1
        return len(names)

    def entries(self) -> tuple[LogEntry, ...]:
        return tuple(e for _, e in self._entries.values())

    def has(self, name: str) -> bool:
        return name in self._entries

    def get(self, name: str) -> LogEntry:
        return self._entries[name][1]


# -- GUI elements (mc_rtc's gui::Label, NumberInput, Checkbox, ArrayInput, Button, plots) ----
@dataclass(frozen=True)
class Label:
    """Read-only text; ``getter`` returns a string or a number (markdown allowed)."""

    name: str
    getter: Callable[[], str | float]


@dataclass(frozen=True)
class Checkbox:
    name: str
    getter: Callable[[], bool]
    setter: Callable[[bool], None]
    hint: str = ""


@dataclass(frozen=True)
class NumberInput:
    name: str
    getter: Callable[[], float]
    setter: Callable[[float], None]
    min: float | None = None
    max: float | None = None
    step: float | None = None
    hint: str = ""


@dataclass(frozen=True)
class ArrayInput:
    """A vector of numbers (a 3-vector renders as viser's vector3 input)."""

    name: str
    getter: Callable[[], np.ndarray]
    setter: Callable[[np.ndarray], None]
    min: tuple[float, ...] | None = None
    max: tuple[float, ...] | None = None
    step: float | None = None
    hint: str = ""


@dataclass(frozen=True)
class Button:
    name: str
    callback: Callable[[], None]
    hint: str = ""


@dataclass(frozen=True)
class Plot:
    """A live time plot of scalar series sampled every tick: ``(label, getter)`` pairs."""

    name: str
    series: tuple[tuple[str, Callable[[], float | None]], ...]
    unit: str = ""
    window: float = 10.0  # [s] shown


@dataclass(frozen=True)
class Arrow:
    """A 3D arrow in the panel's scene (e.g. a reference force at a contact), from ``origin()``
    [m, world] along ``vector()`` (world). A force [N] (``force=True``) is drawn like the
    measured contact forces: at the panel's force scale, ending at ``origin`` (its point of
    application). Either getter may return None: nothing is drawn that frame."""

    name: str
    origin: Callable[[], np.ndarray | None]
    vector: Callable[[], np.ndarray | None]
    color: tuple[int, int, int] = (255, 160, 0)
    force: bool = True  # scaled like the contact forces (False: drawn at its length in metres)


Element = Label | Checkbox | NumberInput | ArrayInput | Button | Plot | Arrow


@dataclass(frozen=True)
class Placed:
    """An element in its category (folder path), with its source."""

    category: tuple[str, ...]
    element: Element
    source: object = field(compare=False)


class Gui:
    """The panel's elements, by source and category (mc_rtc's ``StateBuilder::addElement`` /
    ``removeElements``); the panel renders whatever is here and rebuilds when ``version`` moves."""

    def __init__(self) -> None:
        self._placed: list[Placed] = []
        self.version = 0

    def add(self, source: object, category: tuple[str, ...] | list[str] | str, *elements: Element) -> None:
        cat = (category,) if isinstance(category, str) else tuple(category)
        if not cat or not all(cat):
            raise TelemetryError(f"GUI category {category!r}: one or more non-empty folder names")
        for el in elements:
            for p in self._placed:
                if p.category == cat and p.element.name == el.name and p.source is not source:
                    raise TelemetryError(f"GUI element '{'/'.join(cat)}/{el.name}' already belongs to {_who(p.source)}")
            self._placed = [p for p in self._placed if not (p.category == cat and p.element.name == el.name)]
            self._placed.append(Placed(cat, el, source))
        self.version += 1

    def remove(self, source: object) -> int:
        before = len(self._placed)
        self._placed = [p for p in self._placed if p.source is not source]
        removed = before - len(self._placed)
        if removed:
            self.version += 1
        return removed

    def remove_category(self, category: tuple[str, ...]) -> int:
        """Remove every element in ``category`` and below it."""
        cat = tuple(category)
        before = len(self._placed)
        self._placed = [p for p in self._placed if p.category[:len(cat)] != cat]
        removed = before - len(self._placed)
        if removed:
            self.version += 1
        return removed

    def elements(self) -> tuple[Placed, ...]:
        return tuple(self._placed)

    def find(self, category: tuple[str, ...], name: str) -> Element:
        for p in self._placed:
            if p.category == tuple(category) and p.element.name == name:
                return p.element
        raise KeyError(f"no GUI element '{'/'.join(category)}/{name}'")


def _who(source: object) -> str:
    name = getattr(source, "name", None)
    return f"{type(source).__name__} '{name}'" if name else type(source).__name__
