"""A sweep plan crossed with push ladders, on a fake run: bisected limits per grid point, every
rung with ``--search all``, resume from the store, the table and the figures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fsm_balance.sweep.command import draw
from fsm_balance.sweep.executors import InlineExecutor
from fsm_balance.sweep.grid import parse_grid
from fsm_balance.sweep.plan import PUSH_AXIS, Plan, format_records
from fsm_balance.sweep.runs import Row, RunSpec
from fsm_balance.sweep.schedule import run_jobs
from fsm_balance.sweep.search import parse_ladders
from fsm_balance.sweep.store import Store


class FakeRuns(InlineExecutor):
    """Survives a push up to 100 N x gain (the swept ``k``); records every spec it runs."""

    def __init__(self) -> None:
        super().__init__()
        self.ran: list[RunSpec] = []

    def submit(self, fn: Any, arg: RunSpec, tag: Any) -> None:
        super().submit(self._run, arg, tag)

    def _run(self, spec: RunSpec) -> Row:
        self.ran.append(spec)
        gain = float(next(o for o in spec.overrides if o.startswith("k=")).split("=")[1])
        push = next(o for o in spec.overrides if o.startswith("perturbations="))
        force = abs(float(push.split("force: [")[1].split(",")[0]))
        fell = force > 100.0 * gain
        summary = {"fell": fell, "cop_margin_min": 0.01, "com_error_max": force * 1e-4, "friction_ratio_max": 0.2,
                   "friction_ratio_unbounded": False, "contacts": {"L": {"lifted_ticks": 0, "cop_margin_min": 0.01}},
                   "push_recovery": [{"com_error_peak": force * 1e-4, "settle_time": 1.0}]}
        return {"config": spec.config, "duration": spec.duration, "overrides": list(spec.overrides), "rerun": spec.rerun(),
                "summary": summary}


def _plan(search: str) -> Plan:
    ladders = tuple(parse_ladders("x,-x", "25:300:25", "WAIST_R_S", 3.0, 0.1, search))
    return Plan("c.yaml", ("a=1",), 6.1, None, (parse_grid("k=1,2"),), ladders, "contact")


def test_bisected_limits_per_grid_point_and_direction(tmp_path: Path) -> None:
    plan = _plan("bisect")
    jobs, expected = plan.jobs()
    fake = FakeRuns()
    records = plan.records(run_jobs(jobs, fake, Store(tmp_path), expected))
    limits = {(r["levels"]["k"].label, r["levels"]["direction"].label): (r["push_limit"], r["push_failed"]) for r in records}
    assert limits == {("1", "x"): (100.0, 125.0), ("1", "-x"): (100.0, 125.0), ("2", "x"): (200.0, 225.0), ("2", "-x"): (200.0, 225.0)}
    assert len(fake.ran) <= expected == 4 * 4
    assert all(s.overrides[0] == "a=1" and s.overrides[1] in ("k=1", "k=2") for s in fake.ran)
    table = format_records(records, plan.figure_axes(), True)
    assert "survived [N]" in table.splitlines()[0] and "200" in table
    assert [p.name for p in draw(plan, records, tmp_path, "push_limit")] == ["map_k.png", "heat_k_direction.png"]

    again = FakeRuns()  # the same sweep on the same store runs nothing
    jobs, expected = plan.jobs()
    assert plan.records(run_jobs(jobs, again, Store(tmp_path), expected)) == records and again.ran == []


def test_search_all_runs_every_rung_as_an_axis(tmp_path: Path) -> None:
    plan = _plan("all")
    jobs, expected = plan.jobs()
    records = plan.records(run_jobs(jobs, FakeRuns(), None, expected))
    assert len(records) == expected == 2 * 2 * 12
    assert PUSH_AXIS in [a.name for a in plan.figure_axes()]
    fell = {r["levels"][PUSH_AXIS].value for r in records if r["fell"] and r["levels"]["k"].label == "1"}
    assert fell == {125.0 + 25.0 * i for i in range(8)}
    paths = draw(plan, records, tmp_path, "com_error_max")
    assert [p.name for p in paths] == ["map_push_N.png", "heat_k_push_N.png"]
