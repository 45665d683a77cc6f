"""The packed entity (/full_rate): every series kept at every tick reads back by its flat name, as recorded."""

from __future__ import annotations

import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
from loghelpers import DT, ROOT
from rerun.chunk import RrdReader

from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.log.config import LogConfig
from fsm_balance.log.rates import REPORT_SIGNALS, matches
from fsm_balance.log.reader import NAMES, PACKED, RunLog, read_scalars
from fsm_balance.log.recorder import Recorder

FULL_RATE = ("mine/gappy/*", "mine/late")  # the test's own entries, packed like the report's signals
TICKS = 70


def _gappy(ctl: Controller) -> tuple[float, float] | None:
    """None (no sample) every 3rd tick, a NaN value every 5th: a gap and a NaN must stay apart."""
    if ctl.ticks % 3 == 0:
        return None
    return (np.nan if ctl.ticks % 5 == 0 else float(ctl.ticks), -float(ctl.ticks))


def _record(tmp_path: Path) -> tuple[Path, dict[str, list[tuple[float, float]]]]:
    """A short half_sitting run, flushed every 20 ticks, an entry added at tick 25; and, per tick,
    the values of every series a full-rate pattern matches, read from the getters after the tick."""
    path = tmp_path / "packed.rrd"
    rec = Recorder(path, flush_period=0.1, config=LogConfig(full_rate=FULL_RATE))
    ctl = Controller(load_scenario(ROOT / "configs/half_sitting.yaml", []), recorder=rec)
    ctl.logger.add(rec, "mine/gappy", lambda: _gappy(ctl), labels=("a", "b"))
    owner = object()
    recorded: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for i in range(TICKS):
        if i == 25:  # a layout change: the packed series' names are logged again from here
            ctl.logger.add(owner, "mine/late", lambda: 0.5 * ctl.ticks)
        ctl.tick()
        for entry in ctl.logger.entries():
            value = entry.getter()
            names = [f"{entry.name}/{label}" for label in entry.labels] if entry.labels else [entry.name]
            if value is None:
                continue
            for name, x in zip(names, np.asarray(value, float).reshape(-1)):
                if any(matches(name, p) for p in REPORT_SIGNALS + FULL_RATE):
                    recorded["/" + name].append((float(ctl.observation.time), float(x)))
    rec.close(ctl, summary={"note": "packed"})
    return path, recorded


def test_every_full_rate_series_reads_back_as_recorded(tmp_path: Path) -> None:
    path, recorded = _record(tmp_path)
    assert {"/com/error/x", "/com/error/norm_xy", "/pushes/force/z", "/contacts/LeftFoot/cop/y", "/contacts/RightFoot/force/z",
            "/contacts/LeftFoot/friction_ratio", "/contacts/RightFoot/qp/normal_force_error", "/mine/gappy/a", "/mine/late"} <= set(recorded)
    log = RunLog(path)
    assert {e for e in log.entities() if any(matches(e[1:], p) for p in REPORT_SIGNALS + FULL_RATE)} == set(recorded)
    for name, samples in recorded.items():
        t, v = log.scalars(name)
        np.testing.assert_allclose(t, [s[0] for s in samples], atol=1e-9, err_msg=name)
        np.testing.assert_array_equal(v, [s[1] for s in samples], err_msg=name)  # NaN where a NaN was recorded
    t, a = log.scalars("/mine/gappy/a")
    ticks = np.round(t / DT).astype(int) + 1
    assert np.all(ticks % 3 != 0) and np.isnan(a[ticks % 5 == 0]).all() and len(t) == TICKS - TICKS // 3
    np.testing.assert_array_equal(read_scalars(path, "/mine/late")[1], log.scalars("/mine/late")[1])


def test_one_row_a_tick_for_every_packed_series(tmp_path: Path) -> None:
    """The full-rate series share one entity, one row per tick, named in the viewer (SeriesLines names)."""
    path, recorded = _record(tmp_path)
    rows, names = 0, set()
    for chunk in RrdReader(str(path)).stream().filter(content=PACKED).to_chunks():
        rb = chunk.to_record_batch()
        if NAMES in rb.schema.names:
            names.update(n for ns in rb.column(NAMES).to_pylist() for n in ns)
        else:
            rows += rb.num_rows
    assert rows == TICKS
    assert {"/" + n for n in names} == set(recorded)


def test_a_compacted_log_reads_the_same(tmp_path: Path) -> None:
    """``rerun rrd optimize`` merges chunks (here the packed rows of both layouts, of two widths, into
    one): every series reads back the same."""
    path, _recorded = _record(tmp_path)
    compacted = tmp_path / "compacted.rrd"
    subprocess.run([sys.executable, "-m", "rerun", "rrd", "optimize", "--max-rows", "100000", str(path), "-o", str(compacted)],
                   check=True, capture_output=True)
    a, b = RunLog(path), RunLog(compacted)
    assert a.entities() == b.entities()
    for name in a.entities():
        for x, y in zip(a.scalars(name), b.scalars(name)):
            np.testing.assert_array_equal(x, y, err_msg=name)
