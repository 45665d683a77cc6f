"""The panel process's plot history: a ring of rows ``(t, value...)`` fed in batches.

The control process samples the plots every tick and sends the new rows with each snapshot
(:class:`~fsm_balance.gui.snapshot.Frame`); the panel process keeps the last
:data:`PLOT_HISTORY` of them here and draws a decimated window at the plot rate. One thread
(the panel process's render loop) writes and reads a ring: no lock.
"""

from __future__ import annotations

import numpy as np

PLOT_HISTORY = 2400  # rows kept (12 s at a 5 ms tick)


class Ring:
    """The last ``history`` rows of ``columns`` values; column 0 is the simulated time [s]."""

    def __init__(self, columns: int, history: int = PLOT_HISTORY) -> None:
        self._rows = np.full((history, columns), np.nan)
        self._next = 0
        self._count = 0

    @property
    def columns(self) -> int:
        return int(self._rows.shape[1])

    def clear(self) -> None:
        self._rows[:] = np.nan
        self._next = self._count = 0

    def extend(self, rows: np.ndarray) -> None:
        """Append ``rows`` (n, columns), oldest first; only the last ``history`` are kept."""
        rows = np.asarray(rows, dtype=float).reshape(-1, self.columns)
        size = len(self._rows)
        rows = rows[-size:]
        n = len(rows)
        if n == 0:
            return
        idx = (self._next + np.arange(n)) % size
        self._rows[idx] = rows
        self._next = int((self._next + n) % size)
        self._count = min(self._count + n, size)

    def window(self, seconds: float, max_points: int) -> np.ndarray:
        """The last ``seconds`` [s] of rows, oldest first, decimated to at most ``max_points`` rows."""
        n = self._count
        if n == 0:
            return self._rows[:0]
        rows = np.roll(self._rows, -self._next, axis=0)[len(self._rows) - n:]
        rows = rows[rows[:, 0] >= rows[-1, 0] - seconds]
        step = max(1, int(np.ceil(len(rows) / max_points)))
        return rows[::-1][::step][::-1]
