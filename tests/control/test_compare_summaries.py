"""benchmarks/compare_summaries.py, the behaviour-unchanged check: it flags a moved push peak, a
moved CoM peak and a different ending, and nothing for identical summaries."""

from __future__ import annotations

from typing import Any

from benchmark_script import load


def _module() -> Any:
    return load("compare_summaries")


SUMMARY = {"fell": False, "states_visited": ["Stand", "Balance"], "final_state": "Balance", "com_error_max": 0.0500,
           "push_recovery": [{"time": 3.0, "com_error_peak": 0.0400}, {"time": 6.0, "com_error_peak": 0.0200}]}


def test_identical_summaries_are_the_same() -> None:
    assert _module().differences(SUMMARY, dict(SUMMARY)) == []


def test_a_moved_push_peak_is_flagged() -> None:
    moved = {**SUMMARY, "push_recovery": [{"time": 3.0, "com_error_peak": 0.0400}, {"time": 6.0, "com_error_peak": 0.0205}]}
    out = _module().differences(SUMMARY, moved)
    assert len(out) == 1 and out[0].startswith("push peaks")


def test_a_moved_com_peak_and_a_fall_are_flagged() -> None:
    out = _module().differences(SUMMARY, {**SUMMARY, "fell": True, "com_error_max": 0.0510})
    assert any(o.startswith("fell") for o in out) and any(o.startswith("com_error_max") for o in out)
