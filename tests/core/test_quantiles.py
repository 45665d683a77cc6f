"""LogHistogram: quantiles within its stated precision on known distributions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsm_balance.quantiles import RELATIVE_WIDTH, LogHistogram

FACTOR = math.sqrt(1.0 + RELATIVE_WIDTH) * (1.0 + 1e-12)  # the stated bound (and float rounding of the bin edges)


def filled(values: np.ndarray, **kwargs: float) -> LogHistogram:
    h = LogHistogram(**kwargs)
    for v in values:
        h.add(float(v))
    return h


@pytest.mark.parametrize("q", [0.0, 0.01, 0.25, 0.5, 0.9, 0.99, 1.0])
def test_lognormal_quantiles_within_a_factor_sqrt_r_of_numpys(q: float) -> None:
    values = np.random.default_rng(3).lognormal(mean=0.5, sigma=1.0, size=20_001)  # [ms] tick-like, heavy tail
    h = filled(values)
    exact = float(np.quantile(values, q))
    assert exact / FACTOR <= h.quantile(q) <= exact * FACTOR


def test_even_count_median_interpolates_between_the_two_middle_samples() -> None:
    h = filled(np.array([1.0, 2.0, 3.0, 10.0]))
    assert 2.5 / FACTOR <= h.median() <= 2.5 * FACTOR


def test_a_sample_is_represented_within_the_bound_and_the_bins_are_relative() -> None:
    for x in (1e-5, 3.7e-3, 0.2, 1.0, 42.0, 9.99e4):
        h = filled(np.array([x]))
        assert x / FACTOR <= h.median() <= x * FACTOR
    coarse = filled(np.array([1.0]), relative_width=0.1)
    assert coarse.median() != pytest.approx(1.0, rel=1e-3)  # a wider bin is a coarser answer
    assert 1.0 / math.sqrt(1.1) <= coarse.median() <= math.sqrt(1.1)


def test_zero_negative_and_out_of_range_samples() -> None:
    h = filled(np.array([-2.0, 0.0, 1e-9, 3.0, 4.0]))
    assert h.quantile(0.0) == pytest.approx(-2.0, rel=FACTOR - 1.0)
    assert h.quantile(0.25) == 0.0 and h.median() == 0.0  # |x| < smallest counts as 0
    assert h.quantile(1.0) == pytest.approx(4.0, rel=FACTOR - 1.0)
    big = filled(np.array([1e9]))
    assert big.median() <= 1e5 * FACTOR  # beyond ``largest``: the top bin


def test_nan_is_last_but_not_counted_and_empty_has_no_quantile() -> None:
    h = LogHistogram()
    assert h.median() is None and len(h) == 0 and math.isnan(h.last)
    h.add(2.0)
    h.add(math.nan)
    assert len(h) == 1 and math.isnan(h.last)
    assert 2.0 / FACTOR <= h.median() <= 2.0 * FACTOR


def test_bad_arguments() -> None:
    with pytest.raises(ValueError):
        LogHistogram(relative_width=0.0)
    with pytest.raises(ValueError):
        LogHistogram(smallest=1.0, largest=1.0)
    with pytest.raises(ValueError):
        LogHistogram().quantile(1.5)
