"""How often each log series is written: every tick for the report's signals, ``log.rate`` otherwise.

A series is one value of an entry, named like the rerun entities of the flat layout:
``<entry>/<label>`` for a labelled entry, ``<entry>`` for a scalar or an unlabelled vector (see
:mod:`fsm_balance.log.entries`). Its period in ticks is, in this order:

1. 1 (every tick) for a series matching :data:`REPORT_SIGNALS` or ``log.full_rate``;
2. ``round(1 / (rate dt))`` for an entry that sets its own ``rate`` [Hz]
   (``ctl.logger.add(..., rate=)``; ``rate=math.inf``: every tick);
3. ``round(1 / (log.rate dt))`` otherwise (``log.rate: null``: every tick).

:meth:`Rates.layout` splits an entry accordingly: its full-rate scalar series go into the packed
entity (one row a tick for all of them), the rest into the entry's own entity at its period.

A pattern matches an entity path segment by segment (``fnmatch`` within a segment: ``*`` does not
cross a "/"; ``contacts/*/force/z`` is not ``contacts/LeftFoot/qp/force/z``). A decimated entity
has a row on the ticks ``tick % every == 0``, so series of the same period share their ticks. The 3D view is written every ``round(1 / (log.pose_rate dt))`` ticks.
"""

from __future__ import annotations

from dataclasses import dataclass
from fnmatch import fnmatchcase

from fsm_balance.log.config import LogConfig
from fsm_balance.telemetry import LogEntry

# The entities `fsm-balance report` reads (fsm_balance/log/report.py, report_estimates.py):
# kept at every tick, so its figures and tables are the same whatever the log's rates.
REPORT_SIGNALS: tuple[str, ...] = (
    "com/error/*",  # x, y, z, norm_xy
    "pushes/force/*",
    "contacts/*/cop/x",
    "contacts/*/cop/y",
    "contacts/*/cop_margin",
    "contacts/*/friction_ratio",
    "contacts/*/force/z",
    "contacts/*/normal_force_error",
    "contacts/*/qp/normal_force_error",
    "estimation/*/*/*/*",  # <s>/<gain>/<belief|estimate|truth>/<axis>
)


def matches(name: str, pattern: str) -> bool:
    """Whether the entity path ``name`` matches ``pattern``, segment by segment."""
    parts, want = name.split("/"), pattern.split("/")
    return len(parts) == len(want) and all(fnmatchcase(p, w) for p, w in zip(parts, want))


def every_of(rate: float | None, dt: float) -> int:
    """Ticks between samples at ``rate`` [Hz] for a control period ``dt`` [s] (None: 1)."""
    return 1 if rate is None else max(1, round(1.0 / (rate * dt)))


@dataclass(frozen=True)
class EntryLayout:
    """Where an entry's values go: ``packed`` into the packed entity at every tick, ``own`` into the
    entry's own entity every ``every`` ticks (indexes into the entry's values)."""

    every: int  # [ticks] period of the entry's own entity
    packed: tuple[int, ...]
    own: tuple[int, ...]

    @property
    def first(self) -> int:
        """[ticks] the period the entry is sampled at (its fastest part)."""
        return 1 if self.packed else self.every


class Rates:
    """The period in ticks of every entity, from a scenario's ``log:`` section and control period."""

    def __init__(self, config: LogConfig, dt: float) -> None:
        self.config = config
        self.dt = dt  # [s]
        self.patterns = REPORT_SIGNALS + tuple(p.strip("/") for p in config.full_rate)
        self.default_every = every_of(config.rate, dt)
        self.pose_every = every_of(config.pose_rate, dt)
        self._full: dict[str, bool] = {}  # by entity name (entries are laid out again at every layout change)

    def full_rate(self, name: str) -> bool:
        """Whether the entity ``name`` (a path without the leading "/") is kept at every tick."""
        if name not in self._full:
            self._full[name] = any(matches(name, p) for p in self.patterns)
        return self._full[name]

    def own_every(self, entry: LogEntry) -> int:
        """[ticks] the period of ``entry``'s series that are not kept at every tick."""
        return self.default_every if entry.rate is None else every_of(entry.rate, self.dt)

    def layout(self, entry: LogEntry) -> EntryLayout:
        """The split of ``entry``: labels (or a scalar) matching a full-rate pattern are packed; an
        unlabelled vector that matches one keeps its own entity, written at every tick."""
        if not entry.labels:
            if not self.full_rate(entry.name):
                return EntryLayout(self.own_every(entry), (), tuple(range(entry.size)))
            if entry.size == 1:
                return EntryLayout(1, (0,), ())
            return EntryLayout(1, (), tuple(range(entry.size)))
        full = [self.full_rate(f"{entry.name}/{label}") for label in entry.labels]
        return EntryLayout(self.own_every(entry), tuple(i for i, f in enumerate(full) if f),
                           tuple(i for i, f in enumerate(full) if not f))
