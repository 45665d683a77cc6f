"""The panel's element folders: whatever ``ctl.gui`` holds, rendered as viser widgets.

One viser folder per category path (nested: ``("My state", "Gains")`` is a folder
inside a folder), one widget per element: Label → markdown, Checkbox → checkbox, NumberInput →
number, ArrayInput → vector2/vector3 (text for other sizes), Button → button, Plot → uPlot
chart. Arrows are drawn in the 3D scene (:class:`~fsm_balance.gui.scene.Overlays`). Everything
is rebuilt when ``ctl.gui.version`` moves or a reset controller is attached (the snapshot's
generation).

Runs in the panel process and only writes GUI handles: an element is an
:class:`~fsm_balance.gui.element_values.ElementView`, its value comes from the snapshot (read by
the getters inside the tick), and a user's edit is sent as a ``gui`` command naming the element
(category, name, token) so the next tick calls its setter, ordered and logged like a scripted
action (:mod:`fsm_balance.gui.commands`). A Plot element's rows arrive with the frames into a
:class:`~fsm_balance.gui.rings.Ring` per element.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from fsm_balance.gui.element_values import ElementView, GuiFrame
from fsm_balance.gui.ordered import in_order
from fsm_balance.gui.rings import Ring
from fsm_balance.gui.snapshot import Snapshot

if TYPE_CHECKING:
    from fsm_balance.gui.view import PanelView

PLOT_POINTS = 400
COLORS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6", "#9a6324")


def _from_user(event: Any) -> bool:
    return getattr(event, "client", None) is not None


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return a is not None and b is not None and np.shape(a) == np.shape(b) and bool(np.allclose(a, b, rtol=0.0, atol=1e-12))
    return bool(a == b)


class _Widget:
    """One element's viser handle and the last value shown."""

    def __init__(self, panel: PanelView, gui: viser.GuiApi, el: ElementView, value: Any) -> None:
        self.panel = panel
        self.el = el
        self.seen = value
        self.stale: Any = None  # the value before the user's last edit, until a snapshot shows it applied
        self.handle: Any = None
        hint = el.hint or None
        if el.kind == "Label":
            self.handle = gui.add_markdown(value or "")
        elif el.kind == "Checkbox":
            self.handle = gui.add_checkbox(el.name, initial_value=bool(value), hint=hint)
        elif el.kind == "NumberInput":
            self.handle = gui.add_number(el.name, initial_value=0.0 if value is None else float(value), min=el.min, max=el.max,
                                         step=el.step, hint=hint)
        elif el.kind == "ArrayInput":
            self.handle = self._array(gui, el, value)
        elif el.kind == "Button":
            self.handle = gui.add_button(el.name, hint=hint)
            self.handle.on_click(in_order(lambda _e: self._post("callback")))
        elif el.kind == "Plot":
            series: list[dict[str, Any]] = [{"label": "t [s]"}]
            series += [{"label": label, "stroke": COLORS[i % len(COLORS)], "width": 1.5, "spanGaps": False}
                       for i, label in enumerate(el.series)]
            title = f"{el.name} [{el.unit}]" if el.unit else el.name
            self.handle = gui.add_uplot(tuple(np.zeros(1) for _ in series), tuple(series), title=title, aspect=1.6,
                                        scales={"x": {"time": False}}, legend={"show": True})
        if el.kind in ("Checkbox", "NumberInput", "ArrayInput"):
            self.handle.on_update(in_order(self._on_update))

    def _array(self, gui: viser.GuiApi, el: ElementView, value: Any) -> Any:
        v = np.zeros(3) if value is None else np.asarray(value, dtype=float)
        kwargs = {"min": el.min, "max": el.max, "step": el.step, "hint": el.hint or None}
        if v.shape == (3,):
            return gui.add_vector3(el.name, initial_value=tuple(v), **kwargs)
        if v.shape == (2,):
            return gui.add_vector2(el.name, initial_value=tuple(v), **kwargs)
        return gui.add_text(el.name, initial_value=_text(v), hint=el.hint or None)

    def _post(self, call: str, value: Any = None, shown: Any = None) -> None:
        """A ``gui`` command: the element's setter (with ``value``) or callback, by the next tick."""
        el = self.el
        extra = {"category": el.category, "name": el.name, "token": el.token, "call": call, "value": value}
        data: dict[str, Any] = {"category": "/".join(el.category), "element": el.name}
        if call == "setter":
            data["value"] = shown
        self.panel.post("gui", extra, **data)

    def _on_update(self, event: Any) -> None:
        if not _from_user(event):
            return
        raw = self.handle.value
        if self.el.kind == "Checkbox":
            value: Any = bool(raw)
            shown: Any = value
        elif self.el.kind == "NumberInput":
            value = shown = float(raw)
        else:
            value = np.array([float(x) for x in (raw.replace(",", " ").split() if isinstance(raw, str) else raw)])
            shown = value.tolist()
        self.stale, self.seen = self.seen, value
        self._post("setter", value, shown)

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
        kind = self.el.kind
        if kind == "Label":
            self.handle.content = value
        elif kind in ("Checkbox", "NumberInput"):
            self.handle.value = value
        elif kind == "ArrayInput":
            self.handle.value = _text(value) if isinstance(self.handle.value, str) else tuple(float(x) for x in value)

    def remove(self) -> None:
        if self.handle is not None:
            self.handle.remove()


def _text(v: np.ndarray) -> str:
    return ", ".join(f"{x:g}" for x in v)


class ElementFolders:
    """Every element of ``ctl.gui`` in its folder; see the module docstring."""

    def __init__(self, panel: PanelView, gui: viser.GuiApi) -> None:
        self.panel = panel
        self.gui = gui
        self.rings: dict[int, Ring] = {}  # Plot element token -> its rows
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
        for widget, value in zip(self.widgets, (v for e, v in zip(frame.elements, frame.values) if e.kind != "Arrow")):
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
        for el, value in zip(frame.elements, frame.values):
            if el.kind == "Arrow":
                continue
            with self._folder(el.category):
                self.widgets.append(_Widget(self.panel, self.gui, el, value))
        plots = {e.token for e in frame.elements if e.kind == "Plot"}
        self.rings = {t: r for t, r in self.rings.items() if t in plots}

    def extend_plots(self, rows: dict[int, np.ndarray]) -> None:
        """The Plot elements' rows of one frame (element token -> (n, 1 + series))."""
        for token, new in rows.items():
            ring = self.rings.get(token)
            if ring is None or ring.columns != new.shape[1]:
                ring = self.rings[token] = Ring(new.shape[1])
            ring.extend(new)

    def clear_plots(self) -> None:
        self.rings = {}

    def update_plots(self) -> None:
        """New data for the Plot elements (at the plot rate)."""
        for widget in self.widgets:
            if widget.el.kind != "Plot":
                continue
            ring = self.rings.get(widget.el.token)
            if ring is None:
                continue
            rows = ring.window(widget.el.window, PLOT_POINTS)
            if len(rows) >= 2:
                widget.handle.data = tuple(rows[:, i] for i in range(rows.shape[1]))
