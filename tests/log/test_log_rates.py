"""The log's rates (``log:``): the report's signals at every tick, the rest and the 3D view decimated."""

from __future__ import annotations

import math
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from loghelpers import DT, ROOT, SHARES_THE_LOGGED_RUNS
from rerun.chunk import RrdReader

from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.log.config import LogConfig
from fsm_balance.log.reader import SIM_TIME, RunLog
from fsm_balance.log.recorder import Recorder
from fsm_balance.log.report import make_report
from fsm_balance.log.world import skeleton_chains

pytestmark = SHARES_THE_LOGGED_RUNS

ROW_BYTES = 16 + 8 + 4  # a scalar row without its values: row id, sim_time [ns], list offset (arrow, uncompressed)
ROW_BYTES_3D = 16 + 8 + 8  # a 3D row without its values: row id, sim_time, tick


def _report_lines(md: str) -> list[str]:
    """report.md without the lines that differ by construction: the file, the wall-clock start, the overrides (log.rate)."""
    return [line for line in md.splitlines() if not line.startswith(("| log |", "| started |", "| overrides |"))]


@pytest.mark.parametrize("runs", [("half_sitting_run", "half_sitting_full_rate_run"), ("balance_run", "balance_full_rate_run")])
def test_the_report_of_a_decimated_log_is_unchanged(runs: tuple[str, str], request: pytest.FixtureRequest, tmp_path: Path) -> None:
    """Same figures, same plotted samples (times and values) and same report.md as with every series at every tick."""
    decimated, full = (request.getfixturevalue(name) for name in runs)
    a, b = make_report(decimated.rrd, tmp_path / "decimated"), make_report(full.rrd, tmp_path / "full")
    assert sorted(a.figures) == sorted(b.figures)
    for name, fig in a.figures.items():
        assert [(p.entity, p.label) for p in fig.series] == [(p.entity, p.label) for p in b.figures[name].series]
        for p, q in zip(fig.series, b.figures[name].series):
            np.testing.assert_allclose(np.diff(p.t), DT, atol=1e-9)  # every tick while the signal exists
            np.testing.assert_array_equal(p.t, q.t)
            np.testing.assert_array_equal(p.y, q.y)
    assert _report_lines(a.markdown.read_text()) == _report_lines(b.markdown.read_text())
    assert a.notes == b.notes
    # and the decimation happened: a signal the report does not read has fewer samples
    assert len(RunLog(decimated.rrd).scalars("/joints/q")[0]) < len(RunLog(full.rrd).scalars("/joints/q")[0])


def _run(tmp_path: Path, name: str, config: LogConfig, ticks: int, **recorder: float) -> tuple[Path, Controller]:
    scenario = load_scenario(ROOT / "configs/half_sitting.yaml", [])
    path = tmp_path / f"{name}.rrd"
    rec = Recorder(path, config=config, **recorder)
    ctl = Controller(scenario, recorder=rec)
    ctl.logger.add(rec, "mine/every_tick", lambda: ctl.ticks, rate=math.inf)
    for _ in range(ticks):
        ctl.tick()
    rec.close(ctl, summary={"note": name})
    return path, ctl


def _world_times(path: Path) -> dict[str, np.ndarray]:
    """sim_time [s] of the rows of every temporal /world entity."""
    out: dict[str, list[np.ndarray]] = {}
    for chunk in RrdReader(str(path)).stream().filter(content="/world/**", is_static=False).to_chunks():
        rb = chunk.to_record_batch()
        out.setdefault(str(chunk.entity_path), []).append(rb.column(SIM_TIME).cast("int64").to_numpy() * 1e-9)
    return {e: np.sort(np.concatenate(ts)) for e, ts in out.items()}


def test_entities_are_logged_at_their_configured_rates(tmp_path: Path) -> None:
    ticks = 90
    config = LogConfig(rate=50.0, pose_rate=10.0, full_rate=("tasks/*/eval",))
    path, _ctl = _run(tmp_path, "rates", config, ticks, flush_period=0.1)  # chunks of 20 rows: several flushes
    log = RunLog(path)

    def ticks_of(entity: str) -> np.ndarray:
        return np.round(log.scalars(entity)[0] / DT).astype(int)

    every_tick, at_50_hz = np.arange(ticks), np.arange(0, ticks, 4)  # 50 Hz at 5 ms
    for entity in ("/com/error/x", "/contacts/LeftFoot/cop/y", "/contacts/LeftFoot/force/z", "/pushes/force/z",
                   "/tasks/FSM_posture/eval", "/mine/every_tick"):  # report signals, log.full_rate, rate=inf
        np.testing.assert_array_equal(ticks_of(entity), every_tick, err_msg=entity)
    for entity in ("/joints/q", "/tasks/FSM_posture/weight", "/contacts/LeftFoot/force/x", "/contacts/LeftFoot/qp/force/z",
                   "/base/measured/z", "/perf/tick_ms"):
        np.testing.assert_array_equal(ticks_of(entity), at_50_hz, err_msg=entity)
    world = _world_times(path)
    assert {"/world/robot/base", "/world/com", "/world/robot/skeleton", "/world/control/skeleton", "/world/robot/surfaces"} <= set(world)
    every_pose = round(1.0 / (config.pose_rate * DT))
    for entity, t in world.items():
        assert len(t) in (ticks // every_pose, -(-ticks // every_pose)), entity  # one row per pose period (each part its phase)
        np.testing.assert_allclose(np.diff(t), every_pose * DT, atol=1e-9, err_msg=entity)
    assert RunLog(path).metadata["log"]["pose_rate"] == config.pose_rate


def _size_bound(ctl: Controller, rec_rates: Recorder, seconds: float) -> float:
    """[bytes] the uncompressed rows ``seconds`` of the configured rates give: each entry's own entity's
    rows (row bytes + 8 per value), the packed entity's (one row a tick, 8 bytes per packed value),
    the 3D rows (values counted as 8 bytes though rerun stores 4)."""
    rates = rec_rates.rates
    assert rates is not None
    total, packed = 0.0, 0
    for entry in ctl.logger.entries():
        layout = rates.layout(entry)
        packed += len(layout.packed)
        if layout.own:
            total += seconds / (layout.every * DT) * (ROW_BYTES + 8 * len(layout.own))
    assert packed > 0
    total += seconds / DT * (ROW_BYTES + 8 * packed)
    world = rec_rates.world
    assert world is not None
    widths = [world.base.values.shape[1], world.com.values.shape[1], world.com_reference.values.shape[1],
              world.surface_rows.values.shape[1], *(rows.values.shape[1] for rows in world.skeletons.values())]
    return total + sum(seconds / (rates.pose_every * DT) * (ROW_BYTES_3D + 8 * w) for w in widths)


def test_size_per_simulated_minute_is_within_the_rates_bound(tmp_path: Path) -> None:
    """The growth of the file between a 1 s and a 3 s run (fixed costs cancel: static documents, the
    blueprint, one chunk per entity as both are shorter than the flush period), per simulated
    minute, is below what the configured rates allow uncompressed."""
    config = LogConfig()
    sizes, bounds = [], []
    for seconds in (1.0, 3.0):
        scenario = load_scenario(ROOT / "configs/half_sitting.yaml", [])
        path = tmp_path / f"size_{seconds:g}.rrd"
        rec = Recorder(path, config=config, flush_period=5.0)
        ctl = Controller(scenario, recorder=rec)
        for _ in range(round(seconds / DT)):
            ctl.tick()
        bounds.append(_size_bound(ctl, rec, seconds))
        rec.close(ctl, summary={})
        sizes.append(path.stat().st_size)
    per_minute = (sizes[1] - sizes[0]) * 60.0 / 2.0
    bound = (bounds[1] - bounds[0]) * 60.0 / 2.0
    assert 0.0 < per_minute < bound


def test_skeleton_chains_draw_every_segment_once() -> None:
    """The stick figure's strips form a tree: each joint and surface frame ends one segment, none is
    drawn twice, and a point is repeated only where a chain branches."""
    model = Controller(load_scenario(ROOT / "configs/hand_on_table.yaml", [])).real
    figure = skeleton_chains(model)
    strips = np.split(figure.order, np.cumsum(figure.lengths)[:-1])
    pairs = [(int(a), int(b)) for strip in strips for a, b in pairwise(strip)]
    assert len(pairs) == len(set(pairs))
    n = model.model.njoints
    assert sorted(b for _a, b in pairs) == sorted([j for j in figure.read if j != 1] + [n + k for k in range(len(figure.frames))])
    assert len(figure.order) == len(pairs) + len(figure.lengths) < 2 * len(pairs)
