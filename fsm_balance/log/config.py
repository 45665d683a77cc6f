"""``log:`` the run log's rates (scenario key; :mod:`fsm_balance.log.rates` applies them).

In a rerun file a row costs ~20 bytes (row id, time) plus 8 a value, so a log that writes each
of its ~230 scalar series at 200 Hz grows by ~90 MB per simulated minute. A person reads joint
angles, task errors or the LQR vectors at a few tens of hertz; the signals of ``fsm-balance
report`` stay at the tick rate (packed: one row a tick for all) so its figures and tables do not
change::

    log:
      rate: 25.0        # [Hz] scalar entries that set no rate of their own (null: every tick)
      pose_rate: 25.0   # [Hz] the 3D view (/world: skeletons, base, CoM, surfaces)
      full_rate: []     # more entities kept at every tick, as patterns ("tasks/*/eval")
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from fsm_balance.config.strict import check, positive


def _rate(value: Any) -> str | None:
    return None if value is None else positive(value)


_rate.json_schema = {"exclusiveMinimum": 0}  # type: ignore[attr-defined]  # the bound of the number (null allowed)


@dataclass(frozen=True, kw_only=True)
class LogConfig:
    """Decimation of the rerun log; the report's signals (:data:`~fsm_balance.log.rates.REPORT_SIGNALS`)
    are logged at every tick whatever these say."""

    rate: float | None = field(default=25.0, metadata=check(_rate))  # [Hz] default of scalar entries; None: every tick
    pose_rate: float = field(default=25.0, metadata=check(positive))  # [Hz] the 3D entities under /world
    full_rate: tuple[str, ...] = ()  # entity patterns also kept at every tick ("tasks/*/eval"; fnmatch per path segment)
