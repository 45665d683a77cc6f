"""TickTimer and Stopwatch: stage bookkeeping with a scripted clock (no real timing).

The timer's medians come from histograms (fsm_balance.quantiles): within a factor √1.005 of the
exact ones, hence ``REL``."""

from __future__ import annotations

import threading
import time

import pytest

from fsm_balance import timing
from fsm_balance.quantiles import RELATIVE_WIDTH
from fsm_balance.timing import Stopwatch, TickTimer

REL = (1.0 + RELATIVE_WIDTH) ** 0.5 - 1.0 + 1e-12  # the histograms' relative precision


class FakeClock:
    """perf_counter stand-in that returns scripted instants [s]."""

    def __init__(self, instants: list[float]) -> None:
        self.instants = list(instants)

    def __call__(self) -> float:
        return self.instants.pop(0)


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock([])


def test_marks_split_the_tick_into_consecutive_stages(clock: FakeClock) -> None:
    timer = TickTimer(("a", "b", "c"), clock)
    clock.instants = [10.0, 10.002, 10.005, 10.006, 10.010]
    timer.start()
    timer.mark("a")
    timer.mark("b")
    timer.mark("c")
    total = timer.end()
    assert total == pytest.approx(10.0)
    assert timer.medians() == pytest.approx({"a": 2.0, "b": 3.0, "c": 1.0}, rel=REL)
    assert len(timer) == 1


def test_carve_moves_an_inner_measurement_and_floor_sums_solver_and_physics(clock: FakeClock) -> None:
    timer = TickTimer(clock=clock)
    clock.instants = [0.0, 0.004, 0.009, 0.010]
    timer.start()
    timer.mark("qp")
    timer.carve("qp", "solver", 0.001)
    timer.mark("physics")
    assert timer.current("physics") == pytest.approx(5.0)
    timer.end()
    assert timer.median("qp") == pytest.approx(3.0, rel=REL)
    assert timer.median("solver") == pytest.approx(1.0, rel=REL)
    assert timer.floor_median() == pytest.approx(6.0, rel=REL)


def test_start_clears_the_open_row_and_medians_span_ticks(clock: FakeClock) -> None:
    timer = TickTimer(("a",), clock)
    for dt in (1e-3, 3e-3, 2e-3):
        clock.instants = [0.0, dt, dt]
        timer.start()
        timer.mark("a")
        timer.end()
    assert len(timer) == 3
    assert timer.medians()["a"] == pytest.approx(2.0, rel=REL)


def test_empty_timer_has_no_medians() -> None:
    timer = TickTimer()
    assert set(timer.medians()) == set(timer.stages)
    assert all(v is None for v in timer.medians().values())
    assert timer.floor_median() is None
    assert len(timer) == 0


def test_stopwatch_accumulates_until_lap_and_per_thread(clock: FakeClock) -> None:
    watch = Stopwatch(clock)
    clock.instants = [1.0, 1.5, 2.0, 2.25]
    with watch:
        pass
    with watch:
        pass
    assert watch.lap() == pytest.approx(0.75)
    assert watch.lap() == 0.0
    clock.instants = [5.0, 6.0]
    seen: list[float] = []
    worker = threading.Thread(target=lambda: (watch.__enter__(), watch.__exit__(None, None, None), seen.append(watch.lap())))
    worker.start()
    worker.join()
    assert seen == [pytest.approx(1.0)]
    assert watch.lap() == 0.0


def test_unknown_stage_raises() -> None:
    timer = TickTimer(("a",))
    timer.start()
    with pytest.raises(KeyError):
        timer.mark("b")
    assert len(timer) == 0


def test_use_clock_sets_the_default_clock_of_timers_and_stopwatches(clock: FakeClock) -> None:
    timing.use_clock(clock)
    try:
        timer, watch = TickTimer(("a",)), Stopwatch()
        clock.instants = [0.0, 0.002, 0.002, 0.5, 0.75]
        timer.start()
        timer.mark("a")
        assert timer.end() == pytest.approx(2.0)
        with watch:
            pass
        assert watch.lap() == pytest.approx(0.25)
    finally:
        timing.use_clock(time.perf_counter)
