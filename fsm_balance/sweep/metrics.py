"""Metrics of a row, from its run summary (``fsm_balance.control.runner.summary_of``).

Scalars (None when the run gave none): ``com_error_max`` [m], ``com_error_peak_max`` (largest
per-push peak) [m], ``settle_time_max`` [s] (a push that never settled: None and
``unsettled`` counts it), ``friction_ratio_max`` (inf when unbounded: a sole unloaded),
``cop_margin_min`` [m], ``lifted_ticks`` (all contacts), ``fell``, ``survived``. Lists:
``peaks`` [m] and ``settle_times`` [s], one per push (``push_recovery``).

``survived`` follows ``fsm-balance compare``'s criteria: ``contact`` (no fall, every sole loaded
and its CoP strictly inside from the metrics' settle time on) or ``fall`` (no fall). A row with an
error neither survived nor fell: its metrics are all None but ``error``.
"""

from __future__ import annotations

import math
from typing import Any

from fsm_balance.sweep.runs import Row

CRITERIA = ("contact", "fall")
SCALARS = ("com_error_max", "com_error_peak_max", "settle_time_max", "friction_ratio_max", "cop_margin_min", "lifted_ticks")
UNITS = {"com_error_max": ("CoM error max", "mm", 1e3), "com_error_peak_max": ("push peak max", "mm", 1e3),
         "settle_time_max": ("settle time max", "s", 1.0), "friction_ratio_max": ("friction ratio max", "", 1.0),
         "cop_margin_min": ("CoP margin min", "mm", 1e3), "lifted_ticks": ("lifted ticks", "", 1.0)}


def lifted_ticks(summary: dict[str, Any]) -> int:
    return sum(int(c.get("lifted_ticks") or 0) for c in summary.get("contacts", {}).values())


def friction_ratio(summary: dict[str, Any]) -> float | None:
    """The summary's friction ratio max, inf when it was unbounded (a contact unloaded)."""
    if summary.get("friction_ratio_unbounded"):
        return math.inf
    fr = summary.get("friction_ratio_max")
    return None if fr is None else float(fr)


def survived(summary: dict[str, Any], criterion: str = "contact") -> bool:
    """Whether the run survived (see the module docstring)."""
    if summary["fell"]:
        return False
    if criterion == "fall":
        return True
    margin = summary.get("cop_margin_min")
    return margin is not None and margin > 0.0 and lifted_ticks(summary) == 0


def row_survived(row: Row, criterion: str = "contact") -> bool:
    return "error" not in row and row["summary"] is not None and survived(row["summary"], criterion)


def metrics(row: Row, criterion: str = "contact") -> dict[str, Any]:
    """The metrics of one row (see the module docstring)."""
    if "error" in row or row.get("summary") is None:
        return {**{k: None for k in (*SCALARS, "fell", "survived", "unsettled")}, "peaks": [], "settle_times": [], "error": row.get("error")}
    s = row["summary"]
    recovery = s.get("push_recovery") or []
    peaks = [float(p["com_error_peak"]) for p in recovery]
    settles = [p["settle_time"] for p in recovery]
    settled = [float(t) for t in settles if t is not None]
    return {
        "com_error_max": s.get("com_error_max"),
        "com_error_peak_max": max(peaks) if peaks else None,
        "settle_time_max": max(settled) if settled else None,
        "unsettled": sum(t is None for t in settles),
        "friction_ratio_max": friction_ratio(s),
        "cop_margin_min": s.get("cop_margin_min"),
        "lifted_ticks": lifted_ticks(s),
        "fell": bool(s["fell"]),
        "survived": survived(s, criterion),
        "peaks": peaks,
        "settle_times": settles,
        "error": None,
    }
