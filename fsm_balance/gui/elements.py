"""The panel's element folders: whatever ``ctl.gui`` holds, rendered as viser widgets.

One viser folder per category path (nested: ``("My state", "Gains")`` is a folder
inside a folder), one widget per element: Label → markdown, Checkbox → checkbox, NumberInput →
number, ArrayInput → vector2/vector3 (text for other sizes), Button → button, Plot → uPlot
chart. Arrows are drawn in the 3D scene (:class:`~fsm_balance.gui.scene.Overlays`). Everything
is rebuilt when ``ctl.gui.version`` moves or a reset controller is attached (the snapshot's
generation).

Runs on the render thread and only writes GUI handles: the values come from the snapshot (read
by the getters inside the tick), and a user's edit is posted (``ctl.post("gui", ...)``) so the
next tick calls the element's setter, ordered and logged like a scripted action.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from fsm_balance.gui.element_values import GuiFrame, PlotRings
from fsm_balance.gui.snapshot import Snapshot
from fsm_balance.telemetry import Arrow, ArrayInput, Button, Checkbox, Label, NumberInput, Placed, Plot

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller
    from fsm_balance.gui.panel import Panel

PLOT_POINTS = 400
COLORS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6", "#9a6324")


def _from_user(event: Any) -> bool:
    return getattr(event, "client", None) is not None


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return a is not None and b is not None and np.shape(a) == np.shape(b) and bool(np.allclose(a, b, rtol=0.0, atol=1e-12))
    return bool(a == b)


def _apply(placed: Placed, call: str, *args: Any) -> Any:
    """A command for the tick: call the element's ``setter``/``callback`` if it is still in ``ctl.gui``."""
    category, name, element = placed.category, placed.element.name, placed.element

    def apply(c: Controller) -> None:
        if c.gui.find(category, name) is not element:
            raise KeyError(f"GUI element '{'/'.join(category)}/{name}' was replaced")
        getattr(element, call)(*args)

    return apply


class _Widget:
    """One element's viser handle and the last value shown."""

    def __init__(self, panel: Panel, gui: viser.GuiApi, placed: Placed, value: Any) -> None:
        self.panel = panel
        self.placed = placed
        self.seen = value
        self.stale: Any = None  # the value before the user's last edit, until a snapshot shows it applied
        el = placed.element
        self.handle: Any = None
        if isinstance(el, Label):
            self.handle = gui.add_markdown(value or "")
        elif isinstance(el, Checkbox):
            self.handle = gui.add_checkbox(el.name, initial_value=bool(value), hint=el.hint or None)
        elif isinstance(el, NumberInput):
            self.handle = gui.add_number(el.name, initial_value=0.0 if value is None else float(value), min=el.min, max=el.max,
                                         step=el.step, hint=el.hint or None)
        elif isinstance(el, ArrayInput):
            self.handle = self._array(gui, el, value)
        elif isinstance(el, Button):
            self.handle = gui.add_button(el.name, hint=el.hint or None)
            self.handle.on_click(lambda _e: panel.post("gui", _apply(placed, "callback"), **self._about()))
        elif isinstance(el, Plot):
            series: list[dict[str, Any]] = [{"label": "t [s]"}]
            series += [{"label": label, "stroke": COLORS[i % len(COLORS)], "width": 1.5, "spanGaps": False}
                       for i, (label, _getter) in enumerate(el.series)]
            title = f"{el.name} [{el.unit}]" if el.unit else el.name
            self.handle = gui.add_uplot(tuple(np.zeros(1) for _ in series), tuple(series), title=title, aspect=1.6,
                                        scales={"x": {"time": False}}, legend={"show": True})
        if isinstance(el, (Checkbox, NumberInput, ArrayInput)):
            self.handle.on_update(self._on_update)

    def _array(self, gui: viser.GuiApi, el: ArrayInput, value: Any) -> Any:
        v = np.zeros(3) if value is None else np.asarray(value, dtype=float)
        kwargs = {"min": el.min, "max": el.max, "step": el.step, "hint": el.hint or None}
        if v.shape == (3,):
            return gui.add_vector3(el.name, initial_value=tuple(v), **kwargs)
        if v.shape == (2,):
            return gui.add_vector2(el.name, initial_value=tuple(v), **kwargs)
        return gui.add_text(el.name, initial_value=_text(v), hint=el.hint or None)

    def _about(self, **extra: Any) -> dict[str, Any]:
        return {"category": "/".join(self.placed.category), "element": self.placed.element.name, **extra}

    def _on_update(self, event: Any) -> None:
        if not _from_user(event):
            return
        el = self.placed.element
        raw = self.handle.value
        if isinstance(el, Checkbox):
            value: Any = bool(raw)
            shown: Any = value
        elif isinstance(el, NumberInput):
            value = shown = float(raw)
        else:
            value = np.array([float(x) for x in (raw.replace(",", " ").split() if isinstance(raw, str) else raw)])
            shown = value.tolist()
        self.stale, self.seen = self.seen, value
        self.panel.post("gui", _apply(self.placed, "setter", value), **self._about(value=shown))

    def sync(self, value: Any) -> None:
        """Show the controller's value when it changed by itself (not what the user just typed)."""
        if value is None or self.handle is None:
            return
        if self.stale is not None and _same(value, self.stale):
            return  # a snapshot taken before the tick applied the user's edit
        self.stale = None
        if _same(value, self.seen):
            return
        self.seen = value
        el = self.placed.element
        if isinstance(el, Label):
            self.handle.content = value
        elif isinstance(el, (Checkbox, NumberInput)):
            self.handle.value = value
        elif isinstance(el, ArrayInput):
            self.handle.value = _text(value) if isinstance(self.handle.value, str) else tuple(float(x) for x in value)

    def remove(self) -> None:
        if self.handle is not None:
            self.handle.remove()


def _text(v: np.ndarray) -> str:
    return ", ".join(f"{x:g}" for x in v)


class ElementFolders:
    """Every element of ``ctl.gui`` in its folder; see the module docstring."""

    def __init__(self, panel: Panel, gui: viser.GuiApi, rings: PlotRings) -> None:
        self.panel = panel
        self.gui = gui
        self.rings = rings
        self.key: tuple[int, int] | None = None
        self.folders: dict[tuple[str, ...], Any] = {}
        self.widgets: list[_Widget] = []

    def update(self, snap: Snapshot) -> None:
        frame = snap.gui
        key = (snap.generation, frame.version)
        if key != self.key:
            self.key = key
            self._rebuild(frame)
            return
        for widget, value in zip(self.widgets, (v for p, v in zip(frame.placed, frame.values) if not isinstance(p.element, Arrow))):
            widget.sync(value)

    def _folder(self, category: tuple[str, ...]) -> Any:
        folder = self.folders.get(category)
        if folder is None:
            parent = self._folder(category[:-1]) if len(category) > 1 else None
            if parent is None:
                folder = self.gui.add_folder(category[-1])
            else:
                with parent:
                    folder = self.gui.add_folder(category[-1], expand_by_default=False)
            self.folders[category] = folder
        return folder

    def _rebuild(self, frame: GuiFrame) -> None:
        for widget in self.widgets:
            widget.remove()
        for category in sorted(self.folders, key=len, reverse=True):
            self.folders[category].remove()
        self.folders, self.widgets = {}, []
        for placed, value in zip(frame.placed, frame.values):
            if isinstance(placed.element, Arrow):
                continue
            with self._folder(placed.category):
                self.widgets.append(_Widget(self.panel, self.gui, placed, value))

    def update_plots(self) -> None:
        """New data for the Plot elements (render thread, at the plot rate)."""
        for widget in self.widgets:
            if not isinstance(widget.placed.element, Plot):
                continue
            ring = self.rings.get(widget.placed)
            if ring is None:
                continue
            rows = ring.window(PLOT_POINTS)
            if len(rows) >= 2:
                widget.handle.data = tuple(rows[:, i] for i in range(rows.shape[1]))
