"""Quantiles of an unbounded stream in fixed memory: a log-spaced histogram (run timings).

A run of an hour ticks ~10^6 times; keeping every tick's timing to take its median at the end
grows the process by a few hundred bytes a tick. :class:`LogHistogram` keeps counts instead:
magnitudes in [``smallest``, ``largest``) fall into bins whose edges grow by the factor
``r = 1 + relative_width`` (edge_k = smallest · r^k), one set of bins per sign, plus one bin for
|x| < ``smallest``. Memory is fixed at construction (2·⌈ln(largest/smallest)/ln r⌉ + 1 counts).

Precision. A sample is represented by its bin's geometric centre smallest · r^(k+1/2), within a
factor √r of the sample (|x| in [smallest, largest)); |x| < smallest is represented by 0 (absolute
error < smallest); |x| ≥ largest by the top bin's centre (no bound). :meth:`LogHistogram.quantile`
interpolates linearly between the representatives of the order statistics numpy's default
(``method="linear"``) interpolates between, so for samples of one sign inside the range it is
within a factor √r of ``np.quantile`` of the samples: with the default ``relative_width`` 0.005,
a relative error ≤ √1.005 − 1 ≈ 0.25 %. NaN samples are not counted.
"""

from __future__ import annotations

import math

import numpy as np

RELATIVE_WIDTH = 0.005  # bin edges grow by 0.5 %
SMALLEST = 1e-5  # [ms] 10 ns, below the clocks' resolution: smaller timings count as 0
LARGEST = 1e5  # [ms] 100 s: a longer tick lands in the top bin


class LogHistogram:
    """Counts of a stream of real numbers in log-spaced bins; quantiles within √(1 + relative_width)."""

    def __init__(self, relative_width: float = RELATIVE_WIDTH, smallest: float = SMALLEST, largest: float = LARGEST) -> None:
        if not (relative_width > 0.0 and 0.0 < smallest < largest):
            raise ValueError(f"LogHistogram: need relative_width > 0 and 0 < smallest < largest, got "
                             f"{relative_width}, {smallest}, {largest}")
        self.ratio = 1.0 + relative_width
        self.smallest = float(smallest)
        self._per_log = 1.0 / math.log(self.ratio)  # bins per unit of ln|x|
        self.bins = math.ceil(math.log(largest / smallest) * self._per_log)  # per sign
        self._counts = [0] * (2 * self.bins + 1)  # negatives (descending |x|), zero, positives (a list: cheap to bump)
        self.count = 0
        self.last = math.nan  # the latest sample (NaN before the first)

    def _index(self, x: float) -> int:
        """The bin of ``x``: monotone in x (negative bins first, then the zero bin, then the positive ones)."""
        magnitude = abs(x)
        if magnitude < self.smallest:
            return self.bins
        k = min(self.bins - 1, int(math.log(magnitude / self.smallest) * self._per_log))
        return self.bins + 1 + k if x > 0.0 else self.bins - 1 - k

    def representative(self, index: np.ndarray) -> np.ndarray:
        """The value standing for the samples of bins ``index``: the geometric centre, signed (0 for the zero bin)."""
        k = np.asarray(index) - self.bins
        centre = self.smallest * self.ratio ** (np.abs(k) - 0.5)
        return np.where(k == 0, 0.0, np.sign(k) * centre)

    def add(self, x: float) -> None:
        """Count one sample (NaN: not counted, but it is ``last``)."""
        self.last = x
        if x != x:  # NaN
            return
        self._counts[self._index(x)] += 1
        self.count += 1

    def __len__(self) -> int:
        return self.count

    def quantile(self, q: float) -> float | None:
        """The ``q``-quantile (0 ≤ q ≤ 1) of the samples, as ``np.quantile``'s linear method, within the
        module docstring's precision; None before the first sample."""
        if not 0.0 <= q <= 1.0:
            raise ValueError(f"LogHistogram.quantile: q must be in [0, 1], got {q}")
        if self.count == 0:
            return None
        h = (self.count - 1) * q  # numpy's virtual index (method "linear")
        below = math.floor(h)
        ranks = np.array([below, min(below + 1, self.count - 1)])
        bins = np.searchsorted(np.cumsum(self._counts), ranks, side="right")
        lo, hi = self.representative(bins)
        return float(lo + (h - below) * (hi - lo))

    def median(self) -> float | None:
        """The 0.5-quantile (None before the first sample)."""
        return self.quantile(0.5)
