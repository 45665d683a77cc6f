"""The ladder walks (shared with ``fsm-balance compare``) and the tuning score."""

from __future__ import annotations

import pytest

from fsm_balance.errors import ConfigError
from fsm_balance.sweep.score import FALL, score
from fsm_balance.sweep.search import drive, expected_runs, ladder_search


@pytest.mark.parametrize("limit", [-1, 0, 5, 13, 14])
def test_bisection_finds_the_boundary_in_expected_runs(limit: int) -> None:
    asked: list[int] = []

    def survived(i: int) -> bool:
        asked.append(i)
        return i <= limit

    drive(ladder_search(15, "bisect"), survived)
    assert len(asked) <= expected_runs(15, "bisect") == 4
    ok = [i for i in asked if i <= limit]
    bad = [i for i in asked if i > limit]
    assert max(ok, default=-1) == limit and min(bad, default=15) == limit + 1


def test_linear_stops_at_the_first_failure_and_all_runs_every_rung() -> None:
    asked: list[int] = []
    drive(ladder_search(10, "linear"), lambda i: asked.append(i) or i < 3)
    assert asked == [0, 1, 2, 3]
    asked.clear()
    drive(ladder_search(4, "all"), lambda i: asked.append(i) or False)
    assert asked == [0, 1, 2, 3]
    with pytest.raises(ConfigError, match="--search"):
        next(ladder_search(3, "spiral"))


def _summary(**kw: object) -> dict:
    base = {"fell": False, "friction_ratio_max": 0.2, "friction_ratio_unbounded": False,
            "push_recovery": [{"com_error_peak": 0.05, "settle_time": 1.0}],
            "contacts": {"L": {"cop_margin_min": 0.01, "lifted_ticks": 0}}}
    return {**base, **kw}


def test_score_terms() -> None:
    assert score(_summary(), 1) == pytest.approx(50.0 + 2.0)  # 50 mm peak, 1 s settle
    assert score(_summary(fell=True), 1) == FALL
    never = _summary(push_recovery=[{"com_error_peak": 0.05, "settle_time": None}])
    assert score(never, 1) == pytest.approx(50.0 + 10.0 * 1.0 + 2.0 * 3.0)
    assert score(_summary(), 2) == pytest.approx(52.0 + 100.0)  # one push never measured
    lifted = _summary(contacts={"L": {"cop_margin_min": 0.002, "lifted_ticks": 4}})
    assert score(lifted, 1) == pytest.approx(52.0 + 2.0 * 3.0 + 3.0 * 4)
    assert score(_summary(friction_ratio_max=0.5), 1) == pytest.approx(52.0 + 100.0 * 0.2)
    assert score(_summary(friction_ratio_max=None, friction_ratio_unbounded=True), 1) == pytest.approx(52.0 + 50.0)
    assert score(_summary(friction_ratio_max=0.5), 1, {"fric": 10.0}) == pytest.approx(52.0 + 2.0)
