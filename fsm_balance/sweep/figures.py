"""Sweep figures (matplotlib, Agg): a robustness map over one axis and a heat map over two.

A record is one sweep result: ``{"levels": {axis name: Level}, metric: value, ..., "fell": bool}``.

- :func:`robustness_map` (like the thesis' figure 4.5, where the belief stiffness is scaled
  down 50 % and 70 %: here any swept key → a metric): the metric against one axis, one line per
  combination of the other axes, falls marked with a red cross at their last value, errors (no
  run) with a grey bar at the bottom.
- :func:`heat_map`: the metric over two axes; when other axes vary too, each cell shows the
  worst value over them (largest, or smallest for a margin / a push limit); cells with a fall are
  labelled "fell".
"""

from __future__ import annotations

import math
import re
from collections import defaultdict
from pathlib import Path
from typing import Any

from fsm_balance.sweep.grid import Axis, Level
from fsm_balance.sweep.metrics import UNITS

Record = dict[str, Any]
LOWER_IS_WORSE = ("cop_margin_min", "push_limit")  # the worst of these is the smallest
MAX_SERIES = 12


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def metric_label(metric: str) -> tuple[str, float]:
    """Axis label and display scale of a metric."""
    if metric == "push_limit":
        return "largest survived push [N]", 1.0
    name, unit, scale = UNITS.get(metric, (metric, "", 1.0))
    return (f"{name} [{unit}]" if unit else name), scale


def _position(axis: Axis, level: Level) -> float:
    return float(level.value) if axis.numeric() else float(axis.levels.index(level))  # type: ignore[arg-type]


def _finite(v: Any) -> float | None:
    return float(v) if isinstance(v, (int, float)) and math.isfinite(float(v)) else None


def robustness_map(records: list[Record], axes: list[Axis], x: Axis, metric: str, path: Path) -> Path:
    """``metric`` against axis ``x``; one line per combination of the other axes."""
    plt = _pyplot()
    label, scale = metric_label(metric)
    series: dict[str, list[Record]] = defaultdict(list)
    for r in records:
        key = ", ".join(f"{a.name}={r['levels'][a.name].label}" for a in axes if a is not x and len(a.levels) > 1)
        series[key].append(r)
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    for n, (key, rs) in enumerate(sorted(series.items())):
        rs = sorted(rs, key=lambda r: _position(x, r["levels"][x.name]))
        xs = [_position(x, r["levels"][x.name]) for r in rs]
        ys = [(_finite(r[metric]) * scale if _finite(r[metric]) is not None else math.nan) for r in rs]
        line, = ax.plot(xs, ys, "o-", label=(key or None) if n < MAX_SERIES else None)
        for xv, yv, r in zip(xs, ys, rs):
            if r.get("fell"):
                ax.plot([xv], [yv if math.isfinite(yv) else 0.0], "x", color="red", markersize=11, markeredgewidth=2.5)
            if r.get("error"):
                ax.axvline(xv, ymax=0.04, color="grey", linewidth=4)
    ax.plot([], [], "x", color="red", markersize=9, markeredgewidth=2.5, label="fell")
    if x.log:
        ax.set_xscale("log")
    if not x.numeric():
        ax.set_xticks(range(len(x.levels)), [lv.label for lv in x.levels])
    ax.set_xlabel(x.name)
    ax.set_ylabel(label)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"{label} vs {x.name}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def heat_map(records: list[Record], x: Axis, y: Axis, metric: str, path: Path) -> Path:
    """``metric`` over axes ``x`` (columns) and ``y`` (rows); worst over the other axes."""
    import numpy as np

    plt = _pyplot()
    label, scale = metric_label(metric)
    worst = min if metric in LOWER_IS_WORSE else max
    grid = np.full((len(y.levels), len(x.levels)), np.nan)
    fell = np.zeros_like(grid, dtype=bool)
    for r in records:
        i, j = y.levels.index(r["levels"][y.name]), x.levels.index(r["levels"][x.name])
        v = _finite(r[metric])
        if v is not None:
            grid[i, j] = v * scale if math.isnan(grid[i, j]) else worst(grid[i, j], v * scale)
        fell[i, j] |= bool(r.get("fell"))
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(x.levels), 1.2 + 0.6 * len(y.levels)))
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap="YlOrRd_r" if metric in LOWER_IS_WORSE else "YlOrRd")
    fig.colorbar(image, ax=ax, label=label)
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            text = "fell" if fell[i, j] else ("-" if math.isnan(grid[i, j]) else f"{grid[i, j]:.3g}")
            ax.text(j, i, text, ha="center", va="center", fontsize=7, fontweight="bold" if fell[i, j] else "normal")
    ax.set_xticks(range(len(x.levels)), [lv.label for lv in x.levels], rotation=45, ha="right", fontsize=7)
    ax.set_yticks(range(len(y.levels)), [lv.label for lv in y.levels], fontsize=7)
    ax.set_xlabel(x.name)
    ax.set_ylabel(y.name)
    ax.set_title(label)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def file_name(*parts: str) -> str:
    """A file name from axis names (each run of other characters than letters, digits and ``-``
    becomes one underscore)."""
    return "_".join(re.sub(r"[^A-Za-z0-9-]+", "_", p).strip("_") for p in parts) + ".png"
