"""Streamed push recovery (Metrics.push_recovery over PushWindows) against the former array version."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest

from fsm_balance.control.metrics import Metrics
from fsm_balance.control.push_recovery import SETTLE_THRESHOLD, PushWindows
from fsm_balance.sim.simulator import PushRecord

DT = 0.005  # [s]


def array_recovery(samples: Sequence[tuple[float, float]], pushes: Sequence[PushRecord], threshold: float) -> list[dict[str, Any]]:
    """The array version the streamed one replaced (every (t, error) sample kept)."""
    if not samples:
        return []
    t = np.array([e[0] for e in samples])
    err = np.array([e[1] for e in samples])
    out = []
    starts = [float(p.time) for p in pushes]
    for i, p in enumerate(pushes):
        t0 = starts[i]
        t1 = starts[i + 1] if i + 1 < len(starts) else float("inf")
        window = (t >= t0) & (t < t1)
        if not window.any():
            continue
        tw, ew = t[window], err[window]
        above = np.nonzero(ew >= threshold)[0]
        if above.size == 0:
            settle: float | None = 0.0
        elif above[-1] + 1 < tw.size:
            settle = float(tw[above[-1] + 1] - t0)
        else:
            settle = None
        out.append({"time": t0, "force": list(p.force), "body": p.body, "com_error_peak": float(ew.max()),
                    "settle_time": settle, "threshold": threshold, "window_end": float(tw[-1]),
                    "com_error_end": float(ew[-1])})
    return out


def push(t: float) -> PushRecord:
    return PushRecord(time=t, body="torso", force=(t, -1.0, 0.0), torque=(0.0, 0.0, 0.0), duration=0.1, point=None, source="script")


def run(errors: Sequence[float], push_ticks: Sequence[int], settle_time: float = 0.0) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Tick the metrics as the controller does (pushes before the tick's sample); (streamed, array)."""
    metrics = Metrics(settle_time=settle_time)
    pushes: list[PushRecord] = []
    kept: list[tuple[float, float]] = []
    reference = np.zeros(3)
    for k, e in enumerate(errors):
        t = k * DT
        for _ in range(list(push_ticks).count(k)):
            pushes.append(push(t))
            metrics.push_started(t)
        metrics.record_com(t, np.array([e, 0.0, 0.9]), reference)
        if t >= settle_time:
            kept.append((t, float(np.hypot(e, 0.0))))
    return metrics.push_recovery(pushes), array_recovery(kept, pushes, SETTLE_THRESHOLD)


def test_random_errors_and_pushes_match_the_array_version_exactly() -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        errors = rng.uniform(0.0, 2.0 * SETTLE_THRESHOLD, 400) * (rng.random(400) < 0.7)
        ticks = sorted(rng.choice(400, size=int(rng.integers(1, 6)), replace=True).tolist())
        streamed, array = run(errors, ticks, settle_time=float(rng.uniform(0.0, 0.5)))
        assert streamed == array


def test_a_push_that_never_settles_has_no_settle_time() -> None:
    errors = [0.0] * 10 + [0.01] * 20
    streamed, array = run(errors, [5])
    assert streamed == array
    assert streamed[0]["settle_time"] is None
    assert streamed[0]["com_error_peak"] == 0.01
    assert streamed[0]["window_end"] == pytest.approx(29 * DT)


def test_settle_is_the_first_sample_after_the_last_one_above() -> None:
    errors = [0.0, 0.01, 0.0, 0.0, 0.02, 0.001, 0.001, 0.0]  # above at ticks 1 and 4: settled at tick 5
    streamed, array = run(errors, [0])
    assert streamed == array
    assert streamed[0]["settle_time"] == pytest.approx(5 * DT)


def test_a_push_never_above_the_threshold_settles_at_once() -> None:
    streamed, array = run([0.001] * 10, [2])
    assert streamed == array
    assert streamed[0]["settle_time"] == 0.0


def test_back_to_back_pushes_and_windows_without_samples_give_no_entry() -> None:
    errors = [0.01] * 5 + [0.0] * 5 + [0.01] * 10
    streamed, array = run(errors, [3, 3, 4, 12], settle_time=0.0)  # two pushes at tick 3: the first's window is empty
    assert streamed == array
    assert [r["time"] for r in streamed] == pytest.approx([3 * DT, 4 * DT, 12 * DT])
    assert streamed[0]["settle_time"] is None  # its window (tick 3 only) ends above the threshold


def test_pushes_before_the_metrics_start() -> None:
    errors = [0.01] * 40
    streamed, array = run(errors, [0, 2, 30], settle_time=0.1)  # the first window ends before the metrics start
    assert streamed == array
    assert [r["time"] for r in streamed] == pytest.approx([2 * DT, 30 * DT])


def test_no_samples_no_entries() -> None:
    streamed, array = run([0.01] * 10, [1, 5], settle_time=1.0)
    assert streamed == array == []


def test_push_recovery_needs_the_announced_pushes() -> None:
    metrics = Metrics(settle_time=0.0)
    metrics.push_started(0.5)
    metrics.record_com(0.5, np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="announced"):
        metrics.push_recovery([push(0.5), push(0.6)])
    with pytest.raises(ValueError, match="announced"):
        metrics.push_recovery([push(0.4)])


def test_windows_refuse_a_push_after_a_sample_it_would_cover_or_out_of_order() -> None:
    windows = PushWindows()
    windows.open(1.0)
    windows.sample(1.0, 0.0)
    with pytest.raises(ValueError, match="covers"):
        windows.open(1.0)
    with pytest.raises(ValueError, match="time order"):
        windows.open(0.5)
