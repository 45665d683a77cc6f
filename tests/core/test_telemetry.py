"""Owner-registered telemetry: entries and elements come and go with their source."""

from __future__ import annotations

import numpy as np
import pytest

from fsm_balance.telemetry import Button, Gui, Logger, NumberInput, TelemetryError


class _Src:
    def __init__(self, name: str) -> None:
        self.name = name


def test_logger_entries_follow_their_source() -> None:
    log, a, b = Logger(), _Src("A"), _Src("B")
    value = [1.0, 2.0, 3.0]
    log.add(a, "a/vec", lambda: np.array(value), unit="m", labels=("x", "y", "z"))
    log.add(b, "b/scalar", lambda: 4.0)
    v0 = log.version
    assert [e.name for e in log.entries()] == ["a/vec", "b/scalar"]
    assert np.allclose(log.get("a/vec").sample(), value)
    assert log.get("b/scalar").sample().shape == (1,)
    with pytest.raises(TelemetryError, match="already logged by _Src 'A'"):
        log.add(b, "a/vec", lambda: 0.0)
    assert log.remove(a) == 1
    assert log.version > v0
    assert [e.name for e in log.entries()] == ["b/scalar"]


def test_entry_size_mismatch_and_missing_value() -> None:
    log, a = Logger(), _Src("A")
    e = log.add(a, "a", lambda: np.zeros(2), labels=("x", "y", "z"))
    with pytest.raises(TelemetryError, match="gave 2 values, declared 3"):
        e.sample()
    none = log.add(a, "n", lambda: None, labels=("x", "y"))
    assert np.all(np.isnan(none.sample()))
    with pytest.raises(TelemetryError, match="non-empty path"):
        log.add(a, "/bad", lambda: 0.0)


def test_gui_elements_by_source_and_category() -> None:
    gui, a, b = Gui(), _Src("A"), _Src("B")
    box = {"v": 1.0}
    gui.add(a, ("Balance", "Gains"), NumberInput("k", lambda: box["v"], lambda x: box.update(v=x)))
    gui.add(b, "Other", Button("go", lambda: None))
    assert [p.category for p in gui.elements()] == [("Balance", "Gains"), ("Other",)]
    el = gui.find(("Balance", "Gains"), "k")
    assert isinstance(el, NumberInput)
    el.setter(3.0)
    assert box["v"] == 3.0
    with pytest.raises(TelemetryError, match="already belongs"):
        gui.add(b, ("Balance", "Gains"), Button("k", lambda: None))
    assert gui.remove(a) == 1
    assert gui.remove_category(("Other",)) == 1
    assert gui.elements() == ()


def test_unlabelled_vector_entry() -> None:
    log, a = Logger(), _Src("A")
    e = log.add(a, "x", lambda: np.arange(5.0), size=5)
    assert e.size == 5 and e.sample().shape == (5,)
    with pytest.raises(TelemetryError, match="size 2 but 3 labels"):
        log.add(a, "y", lambda: np.zeros(3), labels=("x", "y", "z"), size=2)
