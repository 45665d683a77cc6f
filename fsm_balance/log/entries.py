"""Buffer whatever ``ctl.logger`` holds, by name, and send it with rerun's column API.

Each :class:`~fsm_balance.telemetry.LogEntry` becomes rerun scalar entities: ``/<name>/<label>``
for a labelled entry (one scalar each), ``/<name>`` for a scalar or an unlabelled vector (one
multi-line entity). Entries sampled on the same ticks share a :class:`Table`: one row per tick
of numpy floats, the getters called in order, nothing sent until a flush.

Layout changes (``ctl.logger.version`` moved, or a new controller): the current tables are
closed and kept until the next flush, new ones are laid out from the entries that exist now. An
entry that appears starts its series there, one that goes stops it; at a flush, an entity's
rows from every table it was in are concatenated into one send job (``rr.send_columns``, ~0.2
ms of CPU per entity: the recorder spreads the jobs over the next ticks). A getter
that returns None leaves a gap (no row) in its series; NaN values are written as NaN.
``LogEntry.rate`` [Hz] decimates an entry to every ``round(1 / (rate dt))``-th tick.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import partial

import numpy as np
import rerun as rr

from fsm_balance.telemetry import LogEntry, Logger, TelemetryError

SIM_TIME = "sim_time"  # duration timeline [s]
TICK = "tick"  # sequence timeline

Key = tuple[str, tuple[str, ...], int]  # (name, labels, size): one series across layouts
Job = Callable[[rr.RecordingStream], None]  # sends buffered rows (copies) to a recording


def entity(*parts: str) -> str:
    """An entity path from raw name parts (escaped: names may hold any character)."""
    return "/" + "/".join(rr.escape_entity_path_part(str(p)) for p in parts)


def entity_paths(entry: LogEntry) -> list[str]:
    """The rerun entities of an entry: one per label, or one for the whole entry."""
    parts = [p for p in entry.name.split("/") if p]
    return [entity(*parts, label) for label in entry.labels] if entry.labels else [entity(*parts)]


def key_of(entry: LogEntry) -> Key:
    return entry.name, entry.labels, entry.size


@dataclass(frozen=True)
class Slot:
    """Where an entry's values sit in its table's rows."""

    entry: LogEntry
    column: int  # the entry's position in the table (its presence flag)
    offset: int  # first value column
    size: int


class Table:
    """Rows of the entries sampled on the same ticks, since the layout they belong to began."""

    def __init__(self, entries: list[LogEntry], every: int, capacity: int) -> None:
        self.every = every  # [ticks] between samples
        self.slots: list[Slot] = []
        offset = 0
        for i, e in enumerate(entries):
            self.slots.append(Slot(e, i, offset, e.size))
            offset += e.size
        self._calls = [(s.entry.getter, s.column, s.offset, s.size) for s in self.slots]
        self.t = np.empty(capacity)  # [s]
        self.tick = np.empty(capacity, dtype=np.int64)
        self.values = np.empty((capacity, offset))
        self.present = np.ones((capacity, len(entries)), dtype=bool)
        self.n = 0

    def sample(self, t: float, tick: int) -> None:
        """Call every getter once and store its value as this tick's row."""
        n = self.n
        if n == self.t.shape[0]:
            self._grow()
        self.t[n] = t
        self.tick[n] = tick
        row, present = self.values[n], self.present[n]
        present[:] = True
        for getter, column, offset, size in self._calls:
            v = getter()
            if v is None:
                present[column] = False
                continue
            try:
                if size == 1:
                    row[offset] = v
                else:
                    row[offset:offset + size] = v
            except (TypeError, ValueError) as exc:
                entry = self.slots[column].entry
                raise TelemetryError(f"log entry '{entry.name}' gave {v!r}; declared {size} values {entry.labels} ({exc})") from None
        self.n = n + 1

    def _grow(self) -> None:
        cap = 2 * self.t.shape[0]
        self.t = np.resize(self.t, cap)
        self.tick = np.resize(self.tick, cap)
        self.values = np.resize(self.values, (cap, self.values.shape[1]))
        self.present = np.resize(self.present, (cap, self.present.shape[1]))

    def rows(self, slot: Slot, times: Times) -> Part:
        """The rows where ``slot``'s entry had a value (copies); ``times``: those of every row."""
        n = self.n
        keep = self.present[:n, slot.column]
        values = self.values[:n, slot.offset:slot.offset + slot.size]
        if keep.all():
            return Part(times, values.copy())
        return Part(Times(self.t[:n][keep], self.tick[:n][keep]), values[keep])


class Times:
    """The times of some rows, and their rerun time columns (built once, shared by the entries
    sampled on every one of these rows)."""

    def __init__(self, t: np.ndarray, tick: np.ndarray) -> None:
        self.t = t  # [s]
        self.tick = tick
        self._index: list[rr.TimeColumn] | None = None

    def index(self) -> list[rr.TimeColumn]:
        if self._index is None:
            self._index = [rr.TimeColumn(SIM_TIME, duration=self.t), rr.TimeColumn(TICK, sequence=self.tick)]
        return self._index


@dataclass(frozen=True)
class Part:
    """An entry's rows from one table."""

    times: Times
    values: np.ndarray  # (rows, size)


class EntryLog:
    """The log entries of the controller being recorded, laid out into tables and flushed."""

    def __init__(self, dt: float, capacity: int) -> None:
        self.dt = dt
        self.capacity = capacity
        self.version: tuple[int, int] | None = None  # (id of the logger, its version) of the current layout
        self.tables: list[Table] = []  # the current layout
        self.closed: list[Table] = []  # earlier layouts with rows not flushed yet
        self.entities: dict[Key, list[str]] = {}  # every entry seen: its entities

    def follow(self, logger: Logger) -> None:
        """Lay out the tables again when the set of entries changed."""
        version = (id(logger), logger.version)
        if version == self.version:
            return
        self.version = version
        self.closed += [tab for tab in self.tables if tab.n]
        groups: dict[int, list[LogEntry]] = defaultdict(list)
        for e in logger.entries():
            every = 1 if e.rate is None else max(1, int(round(1.0 / (e.rate * self.dt))))
            groups[every].append(e)
            self.entities.setdefault(key_of(e), entity_paths(e))
        self.tables = [Table(entries, every, self.capacity if every == 1 else max(1, self.capacity // every))
                       for every, entries in groups.items()]

    def sample(self, t: float, tick: int) -> None:
        for table in self.tables:
            if tick % table.every == 0:
                table.sample(t, tick)

    def take(self) -> list[Job]:
        """Every buffered row, emptied: one send job per entry (its entities)."""
        tables = self.closed + self.tables
        parts: dict[Key, list[Part]] = defaultdict(list)
        for table in tables:
            if table.n == 0:
                continue
            times = Times(table.t[:table.n].copy(), table.tick[:table.n].copy())
            for slot in table.slots:
                part = table.rows(slot, times)
                if len(part.values):
                    parts[key_of(slot.entry)].append(part)
        self.closed = []
        for table in self.tables:
            table.n = 0
        return [partial(_send, paths=self.entities[key], series=series) for key, series in parts.items()]

    def names(self) -> Iterable[str]:
        """Every entry name logged so far."""
        return (k[0] for k in self.entities)


def _send(rec: rr.RecordingStream, *, paths: list[str], series: list[Part]) -> None:
    """One entry's rows (from one or more layouts) to its entities."""
    if len(series) == 1:
        index, values = series[0].times.index(), series[0].values
    else:
        times = Times(np.concatenate([p.times.t for p in series]), np.concatenate([p.times.tick for p in series]))
        index, values = times.index(), np.concatenate([p.values for p in series])
    if len(paths) == 1:
        scalars = values[:, 0] if values.shape[1] == 1 else values
        rec.send_columns(paths[0], indexes=index, columns=rr.Scalars.columns(scalars=scalars))
        return
    for j, path in enumerate(paths):
        rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=np.ascontiguousarray(values[:, j])))
