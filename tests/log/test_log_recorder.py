"""The .rrd of a real run: layout, values against what the controller computed, events, static data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from loghelpers import DT, PUSH, ROOT, SHARES_THE_LOGGED_RUNS, LoggedRun
from rerun.chunk import RrdReader

from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.log.config import LogConfig
from fsm_balance.log.reader import LogError, RunLog, read_events, read_scalars
from fsm_balance.log.recorder import Recorder

pytestmark = SHARES_THE_LOGGED_RUNS


@pytest.fixture(scope="module")
def log(half_sitting_run: LoggedRun) -> RunLog:
    return RunLog(half_sitting_run.rrd)


def test_layout(log: RunLog) -> None:
    expected = [f"/com/{w}/{c}" for w in ("measured", "control", "velocity", "reference", "error") for c in "xyz"]
    expected += ["/com/error/norm_xy", "/joints/q", "/joints/v", "/joints/q_cmd", "/joints/v_cmd", "/joints/tau_qp",
                 "/base/measured/z", "/base/control/yaw", "/qp/success", "/perf/record_ms", "/pushes/force/x",
                 "/tasks/FSM_posture/eval", "/tasks/FSM_posture/weight", "/tasks/Stand_com/eval"]
    for foot in ("LeftFoot", "RightFoot"):
        expected += [f"/contacts/{foot}/{leaf}" for leaf in ("force/z", "moment/x", "cop/x", "cop/y", "cop_margin", "friction_ratio",
                                                             "qp/force/z", "qp/normal_force_error", "cop/limits/x_max")]
    missing = [e for e in expected if not log.has(e)]
    assert not missing
    t, q = log.scalars("/joints/q")
    assert q.shape == (len(t), len(log.metadata["joints"]))
    every = round(1.0 / (log.metadata["log"]["rate"] * DT))  # not a report signal: at log.rate
    np.testing.assert_allclose(t, np.arange(len(t)) * every * DT, atol=1e-9)
    assert len(t) == round(2.0 / DT) // every
    t, _x = log.scalars("/com/error/x")  # a report signal: one row per tick from t = 0, flushes stitched
    np.testing.assert_allclose(t, np.arange(len(t)) * DT, atol=1e-9)
    assert len(t) == round(2.0 / DT)


def test_3d_entities(half_sitting_run: LoggedRun) -> None:
    kinds = {}
    for chunk in RrdReader(str(half_sitting_run.rrd)).stream().filter(content="/world/**", is_static=False).to_chunks():
        kinds.setdefault(str(chunk.entity_path), set()).update(n for n in chunk.to_record_batch().schema.names if ":" in n)
    assert "Transform3D:translation" in kinds["/world/robot/base"]
    assert "Points3D:positions" in kinds["/world/com"]
    assert "LineStrips3D:strips" in kinds["/world/robot/skeleton"]
    assert "LineStrips3D:strips" in kinds["/world/control/skeleton"]
    assert "LineStrips3D:strips" in kinds["/world/robot/surfaces"]


def test_com_error_matches_the_controller(log: RunLog, half_sitting_run: LoggedRun) -> None:
    summary = half_sitting_run.summary
    t, err = read_scalars(half_sitting_run.rrd, "/com/error/norm_xy")
    assert err[-1] == pytest.approx(summary["com_error_final"], rel=1e-12)
    # the metrics and the log both stamp a tick with its observation's time
    window = t >= log.metadata["metrics"]["settle_time"] - 1e-9
    assert err[window].max() == pytest.approx(summary["com_error_max"], rel=1e-12)
    ex, ey, ez = (log.scalars(f"/com/error/{c}")[1] for c in "xyz")
    assert np.hypot(ex, ey) == pytest.approx(err, abs=1e-12)
    for i, c in enumerate("xyz"):
        t_m, measured = log.scalars(f"/com/measured/{c}")
        t_r, reference = log.scalars(f"/com/reference/{c}")
        idx = np.searchsorted(t, t_m)  # those are at log.rate: the error on their ticks
        np.testing.assert_array_equal(t[idx], t_m)
        np.testing.assert_array_equal(t_r, t_m)
        np.testing.assert_allclose((ex, ey, ez)[i][idx], measured - reference, atol=1e-15)


def test_contacts_match_the_summary(log: RunLog, half_sitting_run: LoggedRun) -> None:
    for foot, stats in half_sitting_run.summary["contacts"].items():
        t, margin = log.scalars(f"/contacts/{foot}/cop_margin")
        window = t >= log.metadata["metrics"]["settle_time"] - 1e-9
        assert margin[window].min() == pytest.approx(stats["cop_margin_min"], rel=1e-12)
        assert np.nanmax(log.scalars(f"/contacts/{foot}/friction_ratio")[1][window]) == pytest.approx(stats["friction_ratio_max"], rel=1e-12)
        assert log.scalars(f"/contacts/{foot}/force/z")[1][window].mean() == pytest.approx(stats["normal_force_mean"], rel=1e-9)


def test_events(half_sitting_run: LoggedRun) -> None:
    assert read_events(half_sitting_run.rrd, "/fsm/state") == [(0.0, "INFO", "Stand")]
    texts = [text for _t, _level, text in read_events(half_sitting_run.rrd, "/fsm/events")]
    assert texts[:3] == ["add contact LeftFoot/floor", "add contact RightFoot/floor", "start Stand"]
    (push,) = read_events(half_sitting_run.rrd, "/pushes")
    assert push[0] == pytest.approx(PUSH["at"]) and push[1] == "WARN" and "WAIST_R_S" in push[2] and "[40, 0, 0] N" in push[2]


def test_push_series(log: RunLog) -> None:
    t, fx = log.scalars("/pushes/force/x")
    active = fx != 0.0
    assert np.all(fx[active] == PUSH["force"][0])
    assert t[active][0] == pytest.approx(PUSH["at"]) and np.sum(active) == round(PUSH["duration"] / DT)


def test_static_documents(log: RunLog, half_sitting_run: LoggedRun) -> None:
    meta = log.metadata
    module = load_scenario(half_sitting_run.config, []).module
    for name, surface in module.surfaces.items():
        assert meta["surfaces"][name]["half_extents"] == list(surface.half_extents)
    assert meta["control_mode"] == "position" and meta["dt"] == DT
    assert log.document("/meta/scenario") == half_sitting_run.config.read_text()
    summary = log.summary
    for key in ("com_error_max", "com_error_final", "states_visited", "sim_time", "contacts", "pushes"):
        assert summary[key] == half_sitting_run.summary[key]


def test_the_recorder_logs_its_own_cost(half_sitting_run: LoggedRun) -> None:
    """The recorder times itself into /perf/record_ms (a real duration from the second logged tick
    on: finite, not negative, not all equal; the first has no previous record). How cheap it is is
    measured by benchmarks/bench_recorder.py: timing stays out of tests."""
    _t, ms = read_scalars(half_sitting_run.rrd, "/perf/record_ms")
    ms = ms[1:]
    assert len(ms) > 0 and np.all(np.isfinite(ms)) and np.all(ms >= 0.0) and np.ptp(ms) > 0.0


def test_panel_actions_pushes_and_reset(tmp_path: Path) -> None:
    """Panel commands become /panel entries; a new controller on the same recorder (the panel's
    Reset) continues the timelines."""
    scenario = load_scenario(ROOT / "configs/half_sitting.yaml", [])
    path = tmp_path / "panel.rrd"
    recorder = Recorder(path)
    ctl = Controller(scenario, recorder=recorder)
    ctl.post("push", lambda c: c.push("WAIST_R_S", (0.0, 30.0, 0.0), duration=0.05), body="WAIST_R_S")
    for _ in range(20):
        ctl.tick()
    ctl = Controller(scenario, recorder=recorder)
    for _ in range(10):
        ctl.tick()
    recorder.close(ctl, summary={"note": "test"})
    log = RunLog(path)
    assert [text for _t, _l, text in log.events("/panel")] == ["push body=WAIST_R_S"]
    (push,) = log.events("/pushes")
    assert push[0] == 0.0 and "source" not in push[2] and "(panel)" in push[2]
    t, fy = log.scalars("/pushes/force/y")
    np.testing.assert_allclose(t, np.arange(30) * DT, atol=1e-9)
    assert np.count_nonzero(fy) == round(0.05 / DT)
    assert [s for _t, _l, s in log.events("/fsm/state")] == ["Stand", "Stand"]
    assert log.events("/fsm/state")[1][0] == pytest.approx(20 * DT)
    assert any(text.startswith("reset") for _t, _l, text in log.events("/fsm/events"))
    assert log.summary == {"note": "test"}


def test_reader_errors(tmp_path: Path, half_sitting_run: LoggedRun) -> None:
    with pytest.raises(LogError, match="no run log"):
        read_scalars(tmp_path / "missing.rrd", "/com/error/x")
    with pytest.raises(LogError, match="no scalar series '/com/nope'"):
        read_scalars(half_sitting_run.rrd, "com/nope")


def test_balance_signals_and_reference_wrench(balance_run: LoggedRun) -> None:
    """The balance state's log entries land under their names (unlabelled vectors: one
    multi-channel entity); its reference wrench (surface frame) at capture equals the measured one."""
    log = RunLog(balance_run.rrd)
    _t, x = log.scalars("/balance/x")
    _t, u = log.scalars("/balance/u")
    assert x.ndim == 2 and x.shape[1] > 3 and u.ndim == 2
    assert log.has("/contacts/LeftFoot/reference/moment/x") and log.has("/contacts/RightFoot/reference/force/x")
    for foot in ("LeftFoot", "RightFoot"):
        t_err, err = log.scalars(f"/contacts/{foot}/normal_force_error")
        t_ref, f_ref = log.scalars(f"/contacts/{foot}/reference/force/z")
        t_meas, f_meas = log.scalars(f"/contacts/{foot}/force/z")
        idx = np.searchsorted(t_meas, t_ref)
        np.testing.assert_allclose(t_meas[idx], t_ref, atol=1e-9)
        at_ref = np.searchsorted(t_err, t_ref)  # the reference is at log.rate, the error (a report signal) at every tick
        np.testing.assert_allclose(t_err[at_ref], t_ref, atol=1e-9)
        np.testing.assert_allclose(err[at_ref], f_meas[idx] - f_ref, atol=1e-9)
        assert t_err[0] > 0.1 and abs(err[0]) < 1.0  # [N] the reference is the wrench measured when it was captured
        assert 250.0 < f_ref[0] < 360.0  # about half the weight


def test_reader_pads_a_vector_that_changes_size(tmp_path: Path) -> None:
    """A vector signal can change length (a contact added to the LQR state): NaN-padded to the longest."""
    import rerun as rr

    path = tmp_path / "sizes.rrd"
    rec = rr.RecordingStream("fsm_balance", recording_id="sizes")
    rec.save(path)
    for t0, width in ((0.0, 2), (1.0, 3)):
        ts = t0 + np.arange(4) * DT
        rec.send_columns("/v", indexes=[rr.TimeColumn("sim_time", duration=ts)],
                         columns=rr.Scalars.columns(scalars=np.ones((4, width)) * width))
    rec.flush()
    rec.disconnect()
    t, v = read_scalars(path, "/v")
    assert v.shape == (8, 3) and np.all(np.isnan(v[:4, 2])) and np.all(v[:4, :2] == 2.0) and np.all(v[4:] == 3.0)
    assert np.all(np.diff(t) > 0)


def test_entries_that_come_go_and_decimate(tmp_path: Path) -> None:
    """The recorder logs whatever ``ctl.logger`` holds: an entry added later starts there, a removed
    one stops (and starts again when re-added), a None sample is a gap, ``rate`` decimates."""
    scenario = load_scenario(ROOT / "configs/half_sitting.yaml", [])
    path = tmp_path / "entries.rrd"
    recorder = Recorder(path, flush_period=0.05, config=LogConfig(rate=None))  # 10 ticks: layout changes fall inside and across flushes
    ctl = Controller(scenario, recorder=recorder)
    owner, slow = object(), object()
    ctl.logger.add(slow, "mine/slow", lambda: ctl.ticks, rate=50.0)  # every 4th tick at 5 ms
    ctl.logger.add(slow, "mine/odd", lambda: ctl.ticks if ctl.ticks % 2 else None)
    for i in range(60):
        if i in (7, 33):
            ctl.logger.add(owner, "mine/vec", lambda: (ctl.ticks, -ctl.ticks), labels=("a", "b"))
            ctl.logger.add(owner, "mine/wide", lambda: np.full(5, float(ctl.ticks)), size=5)
        if i == 21:
            assert ctl.logger.remove(owner) == 2
        ctl.tick()
    recorder.close(ctl, summary={"note": "entries"})
    log = RunLog(path)
    t, a = log.scalars("/mine/vec/a")
    ticks = np.round(t / DT).astype(int)  # tick index = ticks - 1 at record time
    np.testing.assert_array_equal(ticks, [*range(7, 21), *range(33, 60)])
    np.testing.assert_array_equal(a, ticks + 1)
    np.testing.assert_array_equal(log.scalars("/mine/vec/b")[1], -(ticks + 1))
    t_wide, wide = log.scalars("/mine/wide")
    assert wide.shape == (len(ticks), 5) and np.all(wide == (ticks + 1)[:, None])
    t_slow, v_slow = log.scalars("/mine/slow")
    np.testing.assert_array_equal(np.round(t_slow / DT).astype(int), np.arange(0, 60, 4))
    t_odd, v_odd = log.scalars("/mine/odd")
    np.testing.assert_array_equal(v_odd, np.arange(1, 61, 2))
    assert len(log.scalars("/joints/q")[0]) == 60  # the framework's entries are untouched by it


def test_close_takes_a_typed_summary(tmp_path: Path) -> None:
    """``close`` writes a mapping, or an object's ``to_json()`` (a dict or a JSON string)."""

    class Summary:
        def __init__(self, text: bool) -> None:
            self.text = text

        def to_json(self) -> object:
            return '{"typed": true}' if self.text else {"typed": True}

    scenario = load_scenario(ROOT / "configs/half_sitting.yaml", [])
    for text in (False, True):
        path = tmp_path / f"typed_{text}.rrd"
        recorder = Recorder(path)
        ctl = Controller(scenario, recorder=recorder)
        ctl.tick()
        recorder.close(ctl, Summary(text))
        assert RunLog(path).summary == {"typed": True}
