"""``fsm-balance report``: the figures plot exactly the logged values; report.md sums the run up."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from loghelpers import DT, PUSH, SHARES_THE_LOGGED_RUNS, LoggedRun

from fsm_balance.cli import main as cli_main
from fsm_balance.log.reader import RunLog, read_scalars
from fsm_balance.log.report import BALANCE_REF, main, make_report, push_spans

FIGURES = ("com_error", "cop", "normal_force", "friction_ratio")

pytestmark = SHARES_THE_LOGGED_RUNS


def _check_plotted(report, rrd: Path) -> None:  # noqa: ANN001
    for fig in report.figures.values():
        assert fig.path.is_file() and fig.path.stat().st_size > 10_000
        assert fig.series
        for p in fig.series:
            t, v = read_scalars(rrd, p.entity)
            np.testing.assert_array_equal(p.t, t)
            np.testing.assert_allclose(p.y, p.scale * v, rtol=1e-12, atol=0.0, equal_nan=True)


def test_report_of_half_sitting(tmp_path: Path, half_sitting_run: LoggedRun) -> None:
    report = make_report(half_sitting_run.rrd, tmp_path)
    assert sorted(report.figures) == sorted(FIGURES)
    _check_plotted(report, half_sitting_run.rrd)
    entities = {p.entity for fig in report.figures.values() for p in fig.series}
    assert {"/com/error/x", "/com/error/y", "/com/error/z"} <= entities
    assert {f"/contacts/{f}/cop/{c}" for f in ("LeftFoot", "RightFoot") for c in "xy"} <= entities
    assert report.figures["com_error"].series[0].scale == 1e3  # plotted in mm
    md = report.markdown.read_text()
    summary = half_sitting_run.summary
    assert f"| horizontal norm | {summary['com_error_max'] * 1e3:.2f} | {summary['com_error_final'] * 1e3:.2f} |" in md
    margin = summary["contacts"]["LeftFoot"]["cop_margin_min"] * 1e3
    assert f"| LeftFoot | {margin:.2f} |" in md
    assert "| 0.000 | Stand |" in md and "WAIST_R_S" in md
    for name in FIGURES:
        assert f"({name}.png)" in md
    assert any("QP's contact force only" in n for n in report.notes)


def test_push_spans(half_sitting_run: LoggedRun) -> None:
    ((t0, t1),) = push_spans(RunLog(half_sitting_run.rrd), DT)
    assert t0 == pytest.approx(PUSH["at"]) and t1 == pytest.approx(PUSH["at"] + PUSH["duration"])


def test_report_of_the_balance_state(tmp_path: Path, balance_run: LoggedRun) -> None:
    report = make_report(balance_run.rrd, tmp_path)
    _check_plotted(report, balance_run.rrd)
    labels = [p.label for p in report.figures["normal_force"].series]
    assert labels.count(BALANCE_REF) == 2
    assert "| Balance |" in report.markdown.read_text()


def test_cli(tmp_path: Path, half_sitting_run: LoggedRun, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(half_sitting_run.rrd), "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "report.md").is_file() and (tmp_path / "out" / "cop.png").is_file()
    assert cli_main(["report", str(tmp_path / "missing.rrd")]) == 2
    assert "no run log" in capsys.readouterr().err


@pytest.mark.slow
def test_report_of_hand_on_table(tmp_path: Path, hand_on_table_run: LoggedRun) -> None:
    """The issue's check: `report` on a hand_on_table run writes the figures, and what they plot is the .rrd."""
    assert main([str(hand_on_table_run.rrd), "--out", str(tmp_path)]) == 0
    report = make_report(hand_on_table_run.rrd, tmp_path / "again")
    assert sorted(report.figures) == sorted(FIGURES)
    for name in FIGURES:
        assert (tmp_path / f"{name}.png").is_file()
    _check_plotted(report, hand_on_table_run.rrd)
    cop_entities = {p.entity for p in report.figures["cop"].series}
    assert {"/contacts/RightHand/cop/x", "/contacts/RightHand/cop/y"} <= cop_entities  # the hand contact is plotted
    md = report.markdown.read_text()
    assert "| RightHand |" in md and "Balance" in md and "WAIST_R_S" in md
