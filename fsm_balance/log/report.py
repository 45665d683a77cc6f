"""``fsm-balance report RUN.rrd [--out DIR]``: thesis-style figures and a markdown summary of a run.

Everything comes from the .rrd (the sole limits from the static ``/meta/run`` document), so a
log copied off the machine that made it is enough. Figures, after chapter 5 of the thesis:

- ``com_error.png``: CoM error (measured − reference) x, y, z [mm] over time;
- ``cop.png``: CoP x and y [mm] of each contact in its sole frame, sole limits dashed;
- ``normal_force.png``: measured − reference normal force [N] per contact, against the balance
  state's reference wrench when it ran and against the QP's contact wrench;
- ``friction_ratio.png``: |f_t| / f_n per contact, the friction coefficient dashed;
- ``estimates.png`` (runs with ``model: {estimate: true}`` only): belief, estimate and truth of
  the contacts' compliance (:mod:`fsm_balance.log.report_estimates`).

Every plot marks the FSM state starts (dotted lines, labelled on top) and the pushes (shaded).
``report.md`` holds the run metadata, CoM error and contact statistics over the summary's
metrics window, the pushes, the state sequence and the figures. The figure functions return
what they plotted (read back from the matplotlib lines), so tests can compare it to the log.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.transforms import blended_transform_factory  # noqa: E402

from fsm_balance.log.reader import RunLog  # noqa: E402
from fsm_balance.log.report_estimates import figure_estimates  # noqa: E402

STYLE = {
    "font.family": "serif",
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 7,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.0,
    "savefig.dpi": 150,
    "savefig.bbox": "tight",
}
WIDTH = 6.3  # [in] a thesis text width
MM = 1e3  # m -> mm
PUSH_COLOR = "tab:red"
BALANCE_REF = "vs. balance reference"
QP_REF = "vs. QP contact force"


@dataclass
class Plotted:
    """One plotted line: ``y`` = ``scale`` × the logged values of ``entity`` at times ``t`` [s]."""

    entity: str
    label: str
    t: np.ndarray
    y: np.ndarray
    scale: float


@dataclass
class Figure:
    name: str
    path: Path
    title: str
    series: list[Plotted] = field(default_factory=list)


@dataclass
class Report:
    out: Path
    markdown: Path
    figures: dict[str, Figure]
    notes: list[str]


@dataclass
class Marks:
    """What every plot marks: state starts (t [s], name) and push spans (start, end) [s]."""

    states: list[tuple[float, str]]
    pushes: list[tuple[float, float]]


def marks_of(log: RunLog, dt: float) -> Marks:
    states = [(t, text) for t, _level, text in log.events("/fsm/state")]
    return Marks(states, push_spans(log, dt))


def push_spans(log: RunLog, dt: float) -> list[tuple[float, float]]:
    """[start, end) [s] of the intervals where a push acts, from ``/pushes/force``."""
    if not log.has("/pushes/force/x"):
        return []
    t, fx = log.scalars("/pushes/force/x")
    fy = log.scalars("/pushes/force/y")[1]
    fz = log.scalars("/pushes/force/z")[1]
    active = np.sqrt(fx**2 + fy**2 + fz**2) > 0.0
    spans = []
    i = 0
    while i < len(t):
        if active[i]:
            j = i
            while j + 1 < len(t) and active[j + 1]:
                j += 1
            spans.append((float(t[i]), float(t[j] + dt)))
            i = j + 1
        else:
            i += 1
    return spans


def _state_labels(states: list[tuple[float, str]], min_gap: float) -> list[tuple[float, str]]:
    """State starts closer than ``min_gap`` [s] share one label ("A → B") so they stay legible."""
    labels: list[tuple[float, str]] = []
    for t, full in sorted(states):
        name = full.rsplit("/", 1)[-1]  # a nested state is labelled by its own name
        if labels and t - labels[-1][0] < min_gap:
            labels[-1] = (labels[-1][0], f"{labels[-1][1]} → {name}")
        else:
            labels.append((t, name))
    return labels


def _mark(axes: Sequence[Axes], marks: Marks) -> None:
    """Shade the pushes and draw the state starts on ``axes`` (labels on the first); call after plotting."""
    for k, ax in enumerate(axes):
        for i, (t0, t1) in enumerate(marks.pushes):
            ax.axvspan(t0, t1, color=PUSH_COLOR, alpha=0.15, lw=0, label="push" if i == 0 else None)
        for t, _name in marks.states:
            ax.axvline(t, color="0.35", ls=":", lw=0.8)
        if k == 0:
            lo, hi = ax.get_xlim()
            for t, label in _state_labels(marks.states, 0.04 * (hi - lo)):
                ax.text(t, 0.97, label, transform=blended_transform_factory(ax.transData, ax.transAxes),
                        rotation=90, fontsize=6, va="top", ha="right", color="0.25",
                        bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.7})


def _line(ax: Axes, log: RunLog, entity: str, scale: float, label: str, **style: Any) -> Plotted:
    t, v = log.scalars(entity)
    (line,) = ax.plot(t, scale * v, label=label, **style)
    return Plotted(entity, label, np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float), scale)


def _limit_to(ax: Axes, main: np.ndarray, other: np.ndarray) -> None:
    """y limits from ``main`` (10 % margin); say so on the plot when ``other`` is cut off."""
    finite = main[np.isfinite(main)]
    if finite.size == 0:
        return
    lo, hi = float(finite.min()), float(finite.max())
    pad = 0.1 * (hi - lo) if hi > lo else max(1.0, abs(hi) * 0.1)
    lo, hi = lo - pad, hi + pad
    ax.set_ylim(lo, hi)
    o = other[np.isfinite(other)]
    if o.size and (o.min() < lo or o.max() > hi):
        ax.text(0.01, 0.04, f"QP line clipped (range {o.min():.0f} … {o.max():.0f} N)", transform=ax.transAxes, fontsize=6, color="0.4")


def _contacts_with(log: RunLog, leaf: str) -> list[str]:
    """Surfaces with a ``/contacts/<s>/<leaf>`` series."""
    out = []
    for e in log.entities("/contacts"):
        parts = e.strip("/").split("/")
        if len(parts) >= 3 and "/".join(parts[2:]) == leaf and parts[1] not in out:
            out.append(parts[1])
    return out


def _colors(names: Sequence[str]) -> dict[str, str]:
    return {n: f"C{i % 10}" for i, n in enumerate(names)}


def _save(fig: Any, out: Path, name: str, title: str, series: list[Plotted]) -> Figure:
    path = out / f"{name}.png"
    fig.savefig(path)
    plt.close(fig)
    return Figure(name, path, title, series)


def figure_com_error(log: RunLog, out: Path, marks: Marks) -> Figure | None:
    """CoM error (measured − reference) x, y, z [mm]."""
    if not log.has("/com/error/x"):
        return None
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(WIDTH, 4.8))
        series = [_line(ax, log, f"/com/error/{c}", MM, f"$c_{c} - c_{c}^{{ref}}$", color="C0") for ax, c in zip(axes, "xyz")]
        for ax, c in zip(axes, "xyz"):
            ax.set_ylabel(f"{c} [mm]")
        axes[-1].set_xlabel("time [s]")
        _mark(axes, marks)
        fig.suptitle("CoM error (measured − reference)", y=1.04)
        return _save(fig, out, "com_error", "CoM error", series)


def figure_cop(log: RunLog, out: Path, marks: Marks, surfaces: dict[str, Any]) -> Figure | None:
    """CoP x and y [mm] per contact in its sole frame; the sole limits dashed."""
    contacts = _contacts_with(log, "cop/x")
    if not contacts:
        return None
    colors = _colors(contacts)
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(2, len(contacts), sharex=True, squeeze=False, figsize=(WIDTH, 3.8))
        series = []
        for j, s in enumerate(contacts):
            half = surfaces.get(s, {}).get("half_extents")
            for i, c in enumerate("xy"):
                ax = axes[i, j]
                series.append(_line(ax, log, f"/contacts/{s}/cop/{c}", MM, f"{s} CoP {c}", color=colors[s]))
                if half is not None:
                    for sign in (-1.0, 1.0):
                        ax.axhline(sign * half[i] * MM, color="k", ls="--", lw=0.8)
                if j == 0:
                    ax.set_ylabel(f"CoP {c} [mm]")
            axes[0, j].set_title(s, pad=18)
            axes[1, j].set_xlabel("time [s]")
        for j in range(len(contacts)):
            _mark(axes[:, j], marks)
        fig.suptitle("Centre of pressure in the sole frame (sole limits dashed)", y=1.06)
        fig.tight_layout()
        return _save(fig, out, "cop", "CoP", series)


def figure_normal_force(log: RunLog, out: Path, marks: Marks) -> Figure | None:
    """Measured − reference normal force [N] per contact (balance reference and QP wrench)."""
    contacts = list(dict.fromkeys(_contacts_with(log, "normal_force_error") + _contacts_with(log, "qp/normal_force_error")))
    if not contacts:
        return None
    colors = _colors(contacts)
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(contacts), 1, sharex=True, squeeze=False, figsize=(WIDTH, 1.6 + 1.4 * len(contacts)))
        series = []
        for ax, s in zip(axes[:, 0], contacts):
            primary = None
            if log.has(f"/contacts/{s}/normal_force_error"):
                primary = _line(ax, log, f"/contacts/{s}/normal_force_error", 1.0, BALANCE_REF, color=colors[s])
                series.append(primary)
            if log.has(f"/contacts/{s}/qp/normal_force_error"):
                qp = _line(ax, log, f"/contacts/{s}/qp/normal_force_error", 1.0, QP_REF, color="0.5", lw=0.7, ls="--")
                series.append(qp)
                if primary is not None:  # the QP's force can spike (a released contact): scale on the balance's
                    _limit_to(ax, primary.y, qp.y)
            ax.set_ylabel(f"{s}\n$f_n - f_n^{{ref}}$ [N]")
            ax.legend(loc="upper right", frameon=False)
        axes[-1, 0].set_xlabel("time [s]")
        _mark(axes[:, 0], marks)
        fig.suptitle("Normal force: measured − reference", y=1.04)
        return _save(fig, out, "normal_force", "normal force error", series)


def figure_friction(log: RunLog, out: Path, marks: Marks, friction: dict[str, float]) -> Figure | None:
    """|f_t| / f_n per contact; the friction coefficients dashed."""
    contacts = _contacts_with(log, "friction_ratio")
    if not contacts:
        return None
    colors = _colors(contacts)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(1, 1, figsize=(WIDTH, 2.6))
        series = [_line(ax, log, f"/contacts/{s}/friction_ratio", 1.0, s, color=colors[s]) for s in contacts]
        for mu in sorted({friction[s] for s in contacts if s in friction}):
            ax.axhline(mu, color="k", ls="--", lw=0.8, label=f"μ = {mu:g}")
        ax.set_ylabel("$|f_t| / f_n$")
        ax.set_xlabel("time [s]")
        ax.set_ylim(bottom=0.0)
        _mark([ax], marks)
        ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False)
        fig.suptitle("Friction ratio", y=1.08)
        return _save(fig, out, "friction_ratio", "friction ratio", series)


# -- markdown -----------------------------------------------------------------------------------
def _window(t: np.ndarray, settle: float) -> np.ndarray:
    """The summary metrics' samples: ticks whose observation time is at least ``settle``."""
    return t >= settle - 1e-9


def _fmt(x: float | None, scale: float = 1.0, digits: int = 2) -> str:
    if x is None or not math.isfinite(x):
        return "–"
    return f"{x * scale:.{digits}f}"


def _com_table(log: RunLog, settle: float, dt: float, summary: dict[str, Any] | None) -> list[str]:
    if not log.has("/com/error/x"):
        return ["No CoM reference was set during the run (no state owned a CoM target).", ""]
    lines = ["| | max abs [mm] | final [mm] |", "|---|---:|---:|"]
    for c in ("x", "y", "z", "norm_xy"):
        t, v = log.scalars(f"/com/error/{c}")
        w = _window(t, settle)
        vals = v[w] if np.any(w) else v
        label = "horizontal norm" if c == "norm_xy" else c
        lines.append(f"| {label} | {_fmt(float(np.max(np.abs(vals))), MM)} | {_fmt(float(vals[-1]), MM)} |")
    if summary is not None:
        lines.append(f"| summary (controller metrics) | {_fmt(summary.get('com_error_max'), MM)} | {_fmt(summary.get('com_error_final'), MM)} |")
    return lines + [""]


def _contact_table(log: RunLog, settle: float, dt: float) -> list[str]:
    contacts = _contacts_with(log, "cop_margin")
    if not contacts:
        return ["No contact statistics in the log.", ""]
    lines = ["| contact | min CoP margin [mm] | max friction ratio | lifted samples | mean normal force [N] |",
             "|---|---:|---:|---:|---:|"]
    for s in contacts:
        t, margin = log.scalars(f"/contacts/{s}/cop_margin")
        _, ratio = log.scalars(f"/contacts/{s}/friction_ratio")
        w = _window(t, settle)
        ratio_w = ratio[w]
        fmax = float(np.nanmax(ratio_w)) if np.any(np.isfinite(ratio_w)) else None
        fz = ""
        if log.has(f"/contacts/{s}/force/z"):
            tf, f = log.scalars(f"/contacts/{s}/force/z")
            fz = _fmt(float(np.mean(f[_window(tf, settle)])) if np.any(_window(tf, settle)) else None, 1.0, 1)
        lines.append(f"| {s} | {_fmt(float(np.min(margin[w])) if np.any(w) else None, MM)} | {_fmt(fmax, 1.0, 3)} | "
                     f"{int(np.sum(~np.isfinite(ratio_w)))} | {fz} |")
    return lines + [""]


def _markdown(log: RunLog, figures: dict[str, Figure], notes: list[str], settle: float, dt: float) -> str:
    meta = log.metadata
    summary = log.summary
    name = Path(str(meta.get("scenario", log.path.stem))).stem
    lines = [f"# Run report: {name}", "", "| | |", "|---|---|"]
    rows = [("scenario", meta.get("scenario")), ("overrides", " ".join(meta.get("overrides") or []) or "–"),
            ("robot", meta.get("robot")), ("control mode", meta.get("control_mode")), ("QP backend", meta.get("backend")),
            ("control period", f"{dt * 1e3:g} ms"), ("started", meta.get("started")), ("log", str(log.path))]
    if summary is not None:
        rows += [("simulated time", f"{summary.get('sim_time', 0.0):.3f} s"), ("status", summary.get("status")),
                 ("fell", "yes" if summary.get("fell") else "no"), ("final state", summary.get("final_state")),
                 ("QP failures", summary.get("qp_failures"))]
    else:
        rows.append(("summary", "missing: the run did not close its log"))
    lines += [f"| {k} | {v} |" for k, v in rows]
    lines += ["", f"Statistics below are over the summary's metrics window: ticks observed at t ≥ {settle:g} s.", ""]
    lines += ["## CoM error (measured − reference)", ""] + _com_table(log, settle, dt, summary)
    lines += ["## Contacts", ""] + _contact_table(log, settle, dt)
    pushes = log.events("/pushes")
    lines += ["## Pushes", ""]
    lines += (["| t [s] | push |", "|---:|---|"] + [f"| {t:.3f} | {text} |" for t, _l, text in pushes]) if pushes else ["None."]
    lines += ["", "## State sequence", "", "| t [s] | state |", "|---:|---|"]
    lines += [f"| {t:.3f} | {text} |" for t, _l, text in log.events("/fsm/state")]
    panel = log.events("/panel")
    if panel:
        lines += ["", "## Panel actions", "", "| t [s] | action |", "|---:|---|"] + [f"| {t:.3f} | {text} |" for t, _l, text in panel]
    lines += ["", "## Figures", ""]
    for fig in figures.values():
        lines += [f"![{fig.title}]({fig.path.name})", ""]
    if notes:
        lines += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    return "\n".join(lines).rstrip() + "\n"


def make_report(log: RunLog | Path, out: Path) -> Report:
    """Write the figures and ``report.md`` of ``log`` into ``out``."""
    log = log if isinstance(log, RunLog) else RunLog(Path(log))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    meta = log.metadata
    dt = float(meta.get("dt", 0.005))
    settle = float(meta.get("metrics", {}).get("settle_time", 0.0))
    friction = {c["robot_surface"]: float(c["friction"]) for c in meta.get("contacts", [])}
    marks = marks_of(log, dt)
    notes: list[str] = []
    figures: dict[str, Figure] = {}
    built = {
        "com_error": figure_com_error(log, out, marks),
        "cop": figure_cop(log, out, marks, meta.get("surfaces", {})),
        "normal_force": figure_normal_force(log, out, marks),
        "friction_ratio": figure_friction(log, out, marks, friction),
    }
    for name, fig in built.items():
        if fig is None:
            notes.append(f"no {name.replace('_', ' ')} figure: the log has no such series")
        else:
            figures[name] = fig
    estimates = figure_estimates(log, out, marks)  # only in runs that estimated their contacts: no note without
    if estimates is not None:
        figures["estimates"] = estimates
    if "normal_force" in figures and not any(p.label == BALANCE_REF for p in figures["normal_force"].series):
        notes.append("no balance-state reference wrench in this run: the normal force is compared to the QP's contact force only")
    markdown = out / "report.md"
    markdown.write_text(_markdown(log, figures, notes, settle, dt))
    return Report(out, markdown, figures, notes)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="fsm-balance report", description="thesis-style figures and a markdown summary from a .rrd log")
    parser.add_argument("log", type=Path, help="a run log (.rrd) written by fsm-balance run")
    parser.add_argument("--out", type=Path, default=None, help="output directory (default: <log name>-report next to the log)")
    args = parser.parse_args(argv)
    out = args.out if args.out is not None else args.log.with_name(f"{args.log.stem}-report")
    report = make_report(args.log, out)
    print(f"report: {report.markdown} ({len(report.figures)} figures)")
    return 0
