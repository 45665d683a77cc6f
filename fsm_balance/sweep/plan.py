"""A sweep's plan: the grid points (crossed axes), optionally each crossed with push ladders, as
jobs for :func:`~fsm_balance.sweep.schedule.run_jobs`; and the records (levels + metrics) of the
rows they produced, for the table and the figures.

Without a ladder each grid point is one run. With ``--push-ladder`` each grid point × direction
is a ladder walked by ``--search``: ``all`` gives one record per rung (the push magnitude is then
an axis named ``push [N]``), ``bisect``/``linear`` one record per ladder with ``push_limit`` (the
largest survived rung [N], ``fsm-balance compare``'s "survived") and the metrics of the run at that
rung (``fell`` marks a ladder with no survived rung).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from fsm_balance.sweep.figures import Record
from fsm_balance.sweep.grid import Axis, Level, cross, overrides_of
from fsm_balance.sweep.metrics import metrics, row_survived
from fsm_balance.sweep.runs import Row, RunSpec
from fsm_balance.sweep.schedule import Job, job_runs, ladder_job, point_job
from fsm_balance.sweep.search import Ladder

PUSH_AXIS = "push [N]"
DIRECTION_AXIS = "direction"


@dataclass(frozen=True)
class Plan:
    config: str
    base: tuple[str, ...]  # the user's --set, before every point's overrides
    duration: float | None  # [s]
    timeout: float | None  # [s] wall clock per run
    axes: tuple[Axis, ...]
    ladders: tuple[Ladder, ...] = ()
    criterion: str = "contact"

    def cases(self) -> list[tuple[tuple[Level, ...], Ladder | None]]:
        """Grid points × ladders (or the bare points), in job order."""
        points = cross(list(self.axes))
        return [(p, lad) for p in points for lad in (self.ladders or (None,))]

    def spec(self, point: tuple[Level, ...]) -> RunSpec:
        return RunSpec(self.config, (*self.base, *overrides_of(point)), self.duration, self.timeout)

    def jobs(self) -> tuple[list[Job], int]:
        """One job per case, and the runs they are expected to take."""
        cases = self.cases()
        jobs = [point_job(self.spec(p)) if lad is None else ladder_job(self.spec(p), lad, self.criterion) for p, lad in cases]
        return jobs, sum(job_runs(lad) for _, lad in cases)

    def table_axes(self) -> list[Axis]:
        """Every axis of the records: the grid's, then the direction and push magnitude of ladders."""
        axes = list(self.axes)
        if self.ladders:
            axes.append(Axis(DIRECTION_AXIS, tuple(Level(lad.direction, ()) for lad in self.ladders)))
            if self.ladders[0].search == "all":
                axes.append(Axis(PUSH_AXIS, tuple(Level(f"{m:g}", (), m) for m in self.ladders[0].magnitudes)))
        return axes

    def figure_axes(self) -> list[Axis]:
        """The axes that vary (more than one level)."""
        return [a for a in self.table_axes() if len(a.levels) > 1]

    def records(self, rows: list[list[Row]]) -> list[Record]:
        """The records of each job's rows (see the module docstring)."""
        out: list[Record] = []
        directions = {lad.direction: Level(lad.direction, ()) for lad in self.ladders}
        for (point, lad), job_rows in zip(self.cases(), rows):
            levels: dict[str, Level] = {a.name: lv for a, lv in zip(self.axes, point)}
            if lad is None:
                out.extend(_record(levels, r, self.criterion) for r in job_rows)
                continue
            levels[DIRECTION_AXIS] = directions[lad.direction]
            rung_of = {lv.overrides[0]: lv for lv in lad.rungs}
            magnitude = {id(r): rung_of[r["overrides"][-1]].value for r in job_rows}
            if lad.search == "all":
                for r in job_rows:
                    out.append(_record({**levels, PUSH_AXIS: Level(f"{magnitude[id(r)]:g}", (), magnitude[id(r)])}, r, self.criterion))
                continue
            survived = [r for r in job_rows if row_survived(r, self.criterion)]
            best = max(survived, key=lambda r: magnitude[id(r)], default=None)
            failed = [magnitude[id(r)] for r in job_rows if not row_survived(r, self.criterion)]
            rec = _record(levels, best, self.criterion) if best is not None else {"levels": levels, **metrics({"error": "-"})}
            rec.update(push_limit=magnitude[id(best)] if best is not None else None, push_failed=min(failed, default=None),
                       fell=best is None, error=None, runs=len(job_rows))
            out.append(rec)
        return out


def _record(levels: dict[str, Level], row: Row, criterion: str) -> Record:
    return {"levels": levels, **metrics(row, criterion), "rerun": row.get("rerun")}


def format_records(records: list[Record], axes: list[Axis], ladder_limits: bool) -> str:
    """A plain-text table: the varying levels, then the metrics (mm, s)."""
    names = [a.name for a in axes]
    cols = ["push_limit", "push_failed"] if ladder_limits else []
    cols += ["com_error_max", "com_error_peak_max", "settle_time_max", "friction_ratio_max", "cop_margin_min", "lifted_ticks", "fell"]
    header = [*names, *(_HEAD.get(c, c) for c in cols), "error"]
    lines = []
    for r in records:
        lines.append([*(r["levels"][n].label for n in names), *(_cell(c, r.get(c)) for c in cols), _short_error(r.get("error"))])
    widths = [max(len(h), *(len(row[i]) for row in lines)) if lines else len(h) for i, h in enumerate(header)]
    text = ["  ".join(h.ljust(w) for h, w in zip(header, widths)), "  ".join("-" * w for w in widths)]
    text += ["  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip() for row in lines]
    return "\n".join(text)


_HEAD = {"push_limit": "survived [N]", "push_failed": "failed [N]", "com_error_max": "CoM err max [mm]",
         "com_error_peak_max": "peak max [mm]", "settle_time_max": "settle max [s]", "friction_ratio_max": "friction max",
         "cop_margin_min": "CoP margin min [mm]", "lifted_ticks": "lifted"}
_SCALE = {"com_error_max": 1e3, "com_error_peak_max": 1e3, "cop_margin_min": 1e3}


def _cell(column: str, value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if column.startswith("push_"):
        return f"{value:g}"
    if value == float("inf"):
        return "inf"
    return f"{value * _SCALE.get(column, 1.0):.{3 if column == 'friction_ratio_max' else 1 if column in _SCALE else 2}f}"


def _short_error(error: str | None) -> str:
    return "" if not error else error.splitlines()[0][:60]
