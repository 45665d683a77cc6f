"""What the panel reads of ``ctl.gui``, inside the tick: element descriptions, values, plot samples.

The panel process never sees an element (its getters and setters are closures over the
controller): it gets an :class:`ElementView` per element, a plain description with a
``token`` naming the element in the control process. :class:`ElementReader` runs in the
:class:`~fsm_balance.gui.snapshot.Sampler` hook when a snapshot is taken (render rate): one value
per element (a Label's text, a Checkbox's bool, a NumberInput's float, an ArrayInput's vector,
an Arrow's origin and vector), and it remembers which element each token names so that a
command from the panel process reaches that element, or fails if it was replaced.
:class:`PlotSampler` samples the series of every Plot element every tick; the rows go to the
panel process in batches. A getter that raises gives None (logged once): a bad plugin must not
stop the loop.
"""

from __future__ import annotations

import logging
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from fsm_balance.gui.rings import PLOT_HISTORY
from fsm_balance.telemetry import Arrow, ArrayInput, Button, Checkbox, Gui, Label, NumberInput, Placed, Plot

log = logging.getLogger("fsm_balance.gui")


@dataclass(frozen=True)
class ArrowValue:
    origin: np.ndarray  # (3,) [m] world
    vector: np.ndarray  # (3,) world (a force [N], or metres)


@dataclass(frozen=True)
class ElementView:
    """One element of ``ctl.gui`` as the panel process sees it (no getter, no setter)."""

    category: tuple[str, ...]
    name: str
    kind: str  # Label, Checkbox, NumberInput, ArrayInput, Button, Plot, Arrow
    token: int  # names the element in the control process (ElementReader.element)
    hint: str = ""
    min: Any = None  # NumberInput: float; ArrayInput: tuple
    max: Any = None
    step: float | None = None
    unit: str = ""  # Plot
    series: tuple[str, ...] = ()  # Plot: the labels
    window: float = 10.0  # Plot: [s] shown
    color: tuple[int, int, int] = (255, 160, 0)  # Arrow
    force: bool = True  # Arrow: scaled like the contact forces


@dataclass(frozen=True)
class GuiFrame:
    """``ctl.gui`` at one snapshot: its elements (in their categories) and their values."""

    version: int  # ctl.gui.version: the panel rebuilds its element folders when it moves
    elements: tuple[ElementView, ...]
    values: tuple[Any, ...]  # one per element: str, bool, float, np.ndarray, ArrowValue, or None

    def arrows(self) -> list[tuple[ElementView, ArrowValue]]:
        return [(e, v) for e, v in zip(self.elements, self.values) if e.kind == "Arrow" and v is not None]


def element_view(placed: Placed) -> ElementView:
    el = placed.element
    common = {"category": placed.category, "name": el.name, "kind": type(el).__name__, "token": id(el)}
    if isinstance(el, (Checkbox, Button)):
        return ElementView(**common, hint=el.hint)
    if isinstance(el, (NumberInput, ArrayInput)):
        return ElementView(**common, hint=el.hint, min=el.min, max=el.max, step=el.step)
    if isinstance(el, Plot):
        return ElementView(**common, unit=el.unit, series=tuple(label for label, _getter in el.series), window=el.window)
    if isinstance(el, Arrow):
        return ElementView(**common, color=tuple(el.color), force=el.force)  # type: ignore[arg-type]
    return ElementView(**common)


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
    if isinstance(el, (Label, Checkbox, NumberInput, ArrayInput)):
        v = _call(placed, el.getter)
        if v is None:
            return None
        if isinstance(el, Label):
            return str(v)
        if isinstance(el, Checkbox):
            return bool(v)
        return float(v) if isinstance(el, NumberInput) else np.array(v, dtype=float).reshape(-1)
    if isinstance(el, Arrow):
        origin, vector = _call(placed, el.origin), _call(placed, el.vector)
        if origin is None or vector is None:
            return None
        return ArrowValue(np.array(origin, dtype=float).reshape(3), np.array(vector, dtype=float).reshape(3))
    return None  # Button, Plot: no value


class ElementReader:
    """Views and values of ``ctl.gui`` (control thread); the views are made again only when its version moves."""

    def __init__(self) -> None:
        self._key: tuple[int, int] | None = None
        self._placed: tuple[Placed, ...] = ()
        self._views: tuple[ElementView, ...] = ()
        self._elements: dict[int, Placed] = {}  # token -> placed element, this version's and the previous ones'

    def read(self, gui: Gui) -> GuiFrame:
        key = (id(gui), gui.version)
        if key != self._key:
            self._key = key
            self._placed = gui.elements()
            self._views = tuple(element_view(p) for p in self._placed)
            current = {id(p.element): p for p in self._placed}
            self._elements = {**{t: e for t, e in self._elements.items() if t not in current}, **current}
            if len(self._elements) > 2 * len(current) + 64:
                self._elements = current
        return GuiFrame(gui.version, self._views, tuple(_value(p) for p in self._placed))

    def element(self, token: int) -> Placed | None:
        """The placed element a view's token names (None once it is long gone)."""
        return self._elements.get(token)


class PlotSampler:
    """Every tick, one row ``(t, series...)`` per Plot element of ``ctl.gui``, kept until :meth:`drain`."""

    def __init__(self, history: int = PLOT_HISTORY) -> None:
        self.history = history
        self._key: tuple[int, int] | None = None
        self._plots: list[Placed] = []
        self._pending: dict[int, deque[np.ndarray]] = {}

    def append(self, gui: Gui, t: float) -> None:
        key = (id(gui), gui.version)
        if key != self._key:
            self._key = key
            self._plots = [p for p in gui.elements() if isinstance(p.element, Plot)]
            self._pending = {id(p.element): self._pending.get(id(p.element), deque(maxlen=self.history)) for p in self._plots}
        for placed in self._plots:
            plot = placed.element
            row = np.full(1 + len(plot.series), np.nan)  # type: ignore[union-attr]
            row[0] = t
            for i, (_label, getter) in enumerate(plot.series):  # type: ignore[union-attr]
                v = _call(placed, getter)
                if v is not None:
                    row[1 + i] = float(v)
            self._pending[id(plot)].append(row)

    def drain(self) -> dict[int, np.ndarray]:
        """The rows since the last drain, per element token (oldest first)."""
        out = {token: np.array(rows) for token, rows in self._pending.items() if rows}
        for rows in self._pending.values():
            rows.clear()
        return out

    def clear(self) -> None:
        self.drain()
