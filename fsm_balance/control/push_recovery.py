"""Push recovery streamed: per push, the CoM error's peak and settle time, in O(1) memory per push.

A push's window runs from its time t0 to the next push's time (the last one's to the end of the
run); the CoM error samples (t, e) [s, m] with t0 ≤ t < t1 are its own. Per window with at least
one sample (``Metrics.push_recovery``'s meaning, unchanged from its array version):

- ``com_error_peak`` = max e, ``window_end`` / ``com_error_end`` = the last sample's t and e;
- ``settle_time``: 0 when no sample reaches ``threshold``; else the time from t0 to the first sample
  after the last one at or above ``threshold`` ("back under it for good"), None when the last
  sample is still at or above it (it never settled before the next push, or the run ended).

A window with no sample (a push at the time of the next one, or every sample dropped by the
metrics' settle time) gives no entry. Streaming needs the push times before the samples they
cover: :meth:`PushWindows.open` a window when the push is applied (the controller does so inside
the tick, before that tick's sample), then :meth:`PushWindows.sample` every sample in time order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SETTLE_THRESHOLD = 0.003  # [m] "settled": the CoM error back under 3 mm


@dataclass
class PushWindow:
    """The running figures of one push's window."""

    start: float  # [s] t0, the push's time
    samples: int = 0
    peak: float = -math.inf  # [m]
    ever_above: bool = False  # a sample reached the threshold
    settled_at: float | None = None  # [s] first sample after the latest one at or above the threshold
    end: float = math.nan  # [s] the last sample's time
    error_end: float = math.nan  # [m] the last sample's error

    def settle_time(self) -> float | None:
        """[s] from the push to "under the threshold for good" (0 if never above it, None if not settled)."""
        if not self.ever_above:
            return 0.0
        return None if self.settled_at is None else self.settled_at - self.start


class PushWindows:
    """One :class:`PushWindow` per push, fed sample by sample (see the module docstring)."""

    def __init__(self, threshold: float = SETTLE_THRESHOLD) -> None:
        self.threshold = threshold  # [m]
        self.windows: list[PushWindow] = []
        self._last_sample = -math.inf  # [s]

    def open(self, t0: float) -> None:
        """A push at ``t0`` [s]: it closes the current window and opens its own."""
        if self.windows and t0 < self.windows[-1].start:
            raise ValueError(f"PushWindows.open: pushes come in time order, got {t0} after {self.windows[-1].start}")
        if t0 <= self._last_sample:
            raise ValueError(f"PushWindows.open: a push at {t0} s comes after the sample at {self._last_sample} s it covers")
        self.windows.append(PushWindow(start=float(t0)))

    def sample(self, t: float, error: float) -> None:
        """The CoM error ``error`` [m] at ``t`` [s] (times increasing)."""
        self._last_sample = t
        if not self.windows:
            return
        w = self.windows[-1]
        w.samples += 1
        w.peak = max(w.peak, error)
        w.end, w.error_end = t, error
        if error >= self.threshold:
            w.ever_above, w.settled_at = True, None
        elif w.ever_above and w.settled_at is None:
            w.settled_at = t
