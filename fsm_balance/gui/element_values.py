"""What the panel reads of ``ctl.gui``, inside the tick: element values and plot samples.

The render thread never calls a getter. :func:`read_values` runs in the :class:`Sampler`
hook when a snapshot is taken (render rate): one value per element (a Label's text, a
Checkbox's bool, a NumberInput's float, an ArrayInput's vector, an Arrow's origin and vector).
:class:`PlotRings` samples the series of every Plot element every tick into a ring the render
thread reads. A getter that raises gives None (logged once): a bad plugin must not stop the loop.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from fsm_balance.telemetry import Arrow, ArrayInput, Checkbox, Gui, Label, NumberInput, Placed, Plot

log = logging.getLogger("fsm_balance.gui")

PLOT_HISTORY = 2400  # ticks kept per plot (12 s at 5 ms)


@dataclass(frozen=True)
class ArrowValue:
    origin: np.ndarray  # (3,) [m] world
    vector: np.ndarray  # (3,) world (a force [N], or metres)


@dataclass(frozen=True)
class GuiFrame:
    """``ctl.gui`` at one snapshot: its elements (in their categories) and their values."""

    version: int  # ctl.gui.version: the panel rebuilds its element folders when it moves
    placed: tuple[Placed, ...]
    values: tuple[Any, ...]  # one per element: str, bool, float, np.ndarray, ArrowValue, or None

    def arrows(self) -> list[tuple[Placed, ArrowValue]]:
        return [(p, v) for p, v in zip(self.placed, self.values) if isinstance(p.element, Arrow) and v is not None]


_failed: set[tuple[str, str]] = set()


def _call(placed: Placed, fn: Any) -> Any:
    try:
        return fn()
    except Exception as exc:
        key = ("/".join(placed.category), placed.element.name)
        if key not in _failed:
            _failed.add(key)
            log.exception("panel element %s/%s: getter failed: %s", *key, exc)
        return None


def _value(placed: Placed) -> Any:
    el = placed.element
    if isinstance(el, Label):
        v = _call(placed, el.getter)
        return None if v is None else str(v)
    if isinstance(el, Checkbox):
        v = _call(placed, el.getter)
        return None if v is None else bool(v)
    if isinstance(el, NumberInput):
        v = _call(placed, el.getter)
        return None if v is None else float(v)
    if isinstance(el, ArrayInput):
        v = _call(placed, el.getter)
        return None if v is None else np.array(v, dtype=float).reshape(-1)
    if isinstance(el, Arrow):
        origin, vector = _call(placed, el.origin), _call(placed, el.vector)
        if origin is None or vector is None:
            return None
        return ArrowValue(np.array(origin, dtype=float).reshape(3), np.array(vector, dtype=float).reshape(3))
    return None  # Button, Plot: no value


def read_values(gui: Gui) -> GuiFrame:
    """Every element's current value (control thread)."""
    placed = gui.elements()
    return GuiFrame(gui.version, placed, tuple(_value(p) for p in placed))


class PlotRing:
    """A ring of (t, series...) samples of one Plot element."""

    def __init__(self, placed: Placed, history: int = PLOT_HISTORY) -> None:
        if not isinstance(placed.element, Plot):
            raise TypeError(f"PlotRing needs a Plot element, got {type(placed.element).__name__} '{placed.element.name}'")
        self.placed = placed
        self.plot: Plot = placed.element
        self._rows = np.full((history, 1 + len(self.plot.series)), np.nan)
        self._next = 0
        self._count = 0
        self._lock = threading.Lock()

    def append(self, t: float) -> None:
        row = np.full(self._rows.shape[1], np.nan)
        row[0] = t
        for i, (_label, getter) in enumerate(self.plot.series):
            v = _call(self.placed, getter)
            if v is not None:
                row[1 + i] = float(v)
        with self._lock:
            self._rows[self._next] = row
            self._next = (self._next + 1) % len(self._rows)
            self._count = min(self._count + 1, len(self._rows))

    def window(self, max_points: int) -> np.ndarray:
        """The last ``plot.window`` seconds, oldest first, decimated to at most ``max_points`` rows."""
        with self._lock:
            n = self._count
            rows = np.roll(self._rows, -self._next, axis=0)[len(self._rows) - n:] if n else self._rows[:0]
        if n == 0:
            return rows
        rows = rows[rows[:, 0] >= rows[-1, 0] - self.plot.window]
        step = max(1, int(np.ceil(len(rows) / max_points)))
        return rows[::-1][::step][::-1]


class PlotRings:
    """The rings of the Plot elements in ``ctl.gui``, re-made when its version moves (control thread)."""

    def __init__(self) -> None:
        self.version: tuple[int, int] | None = None
        self.rings: dict[tuple[tuple[str, ...], str], PlotRing] = {}

    def append(self, gui: Gui, t: float) -> None:
        version = (id(gui), gui.version)
        if version != self.version:
            self.version = version
            plots = [p for p in gui.elements() if isinstance(p.element, Plot)]
            kept = {k: r for k, r in self.rings.items() if any(r.placed.element is p.element for p in plots)}
            self.rings = {(p.category, p.element.name): kept.get((p.category, p.element.name)) or PlotRing(p) for p in plots}
        for ring in self.rings.values():
            ring.append(t)

    def get(self, placed: Placed) -> PlotRing | None:
        ring = self.rings.get((placed.category, placed.element.name))
        return ring if ring is not None and ring.plot is placed.element else None
