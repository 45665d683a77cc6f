"""Buffer whatever ``ctl.logger`` holds, by name, and send it with rerun's column API.

Each :class:`~fsm_balance.telemetry.LogEntry` becomes rerun scalar entities: ``/<name>/<label>``
for a labelled entry (one scalar each), ``/<name>`` for a scalar or an unlabelled vector (one
multi-line entity). Each entity has a period in ticks (:class:`~fsm_balance.log.rates.Rates`:
every tick for the report's signals, the log's rate otherwise). Entries sampled on the same
ticks (the fastest of their entities) share a :class:`Table`: one row per sampled tick of numpy
floats, the getters called in order, nothing sent until the table holds ``capacity`` rows, so a
decimated table covers a longer span per chunk (every rerun chunk costs ~1 kB of schema).

Layout changes (``ctl.logger.version`` moved, or a new controller): the current tables are
closed and kept until the next flush, new ones are laid out from the entries that exist now. An
entry that appears starts its series there, one that goes stops it; at a flush, an entity's
rows from every table it was in are concatenated into one send job (``rr.send_columns``, ~0.2
ms of CPU per entity: the recorder spreads the jobs over the next ticks). A getter
that returns None leaves a gap (no row) in its series; NaN values are written as NaN.
Scalar series are on the ``sim_time`` timeline only (the tick index is ``sim_time / dt``; a
second timeline would cost ~15 % of the file).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import partial

import numpy as np
import rerun as rr

from fsm_balance.log.rates import Rates
from fsm_balance.telemetry import LogEntry, Logger, TelemetryError

SIM_TIME = "sim_time"  # duration timeline [s]
TICK = "tick"  # sequence timeline (events and the 3D view)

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
    every: tuple[int, ...]  # [ticks] period of each of the entry's entities


class Table:
    """Rows of the entries sampled on the same ticks, since the layout they belong to began."""

    def __init__(self, entries: list[tuple[LogEntry, list[int]]], every: int, capacity: int) -> None:
        self.every = every  # [ticks] between samples
        self.capacity = capacity  # rows at which the table is due for a flush
        self.slots: list[Slot] = []
        offset = 0
        for i, (e, periods) in enumerate(entries):
            self.slots.append(Slot(e, i, offset, e.size, tuple(periods)))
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
    """The times of some rows, and their rerun time column (built once, shared by the entries
    sampled on every one of these rows)."""

    def __init__(self, t: np.ndarray, tick: np.ndarray) -> None:
        self.t = t  # [s]
        self.tick = tick
        self._index: list[rr.TimeColumn] | None = None

    def index(self) -> list[rr.TimeColumn]:
        if self._index is None:
            self._index = [rr.TimeColumn(SIM_TIME, duration=self.t)]
        return self._index


@dataclass(frozen=True)
class Part:
    """An entry's rows from one table."""

    times: Times
    values: np.ndarray  # (rows, size)


class EntryLog:
    """The log entries of the controller being recorded, laid out into tables and flushed."""

    def __init__(self, rates: Rates, capacity: int) -> None:
        self.rates = rates
        self.capacity = capacity  # rows of a table's chunk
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
        groups: dict[int, list[tuple[LogEntry, list[int]]]] = defaultdict(list)
        for e in logger.entries():
            periods = self.rates.entity_every(e)
            groups[min(periods)].append((e, periods))
            self.entities.setdefault(key_of(e), entity_paths(e))
        self.tables = [Table(entries, every, self.capacity) for every, entries in groups.items()]

    def sample(self, t: float, tick: int) -> None:
        for table in self.tables:
            if tick % table.every == 0:
                table.sample(t, tick)

    def take(self, every_table: bool = False) -> list[Job]:
        """Send jobs (one per entry) for the tables that hold ``capacity`` rows, the closed ones,
        and with ``every_table`` all of them; those tables emptied."""
        tables = self.closed + [tab for tab in self.tables if tab.n and (every_table or tab.n >= tab.capacity)]
        parts: dict[Key, list[Part]] = defaultdict(list)
        periods: dict[Key, tuple[int, ...]] = {}
        for table in tables:
            times = Times(table.t[:table.n].copy(), table.tick[:table.n].copy())
            for slot in table.slots:
                part = table.rows(slot, times)
                if len(part.values):
                    parts[key_of(slot.entry)].append(part)
                    periods[key_of(slot.entry)] = slot.every
            table.n = 0
        self.closed = []
        return [partial(_send, paths=self.entities[key], every=periods[key], series=series) for key, series in parts.items()]

    def names(self) -> Iterable[str]:
        """Every entry name logged so far."""
        return (k[0] for k in self.entities)


def _send(rec: rr.RecordingStream, *, paths: list[str], every: tuple[int, ...], series: list[Part]) -> None:
    """One entry's rows (from one or more layouts) to its entities, each on the ticks of its period."""
    if len(series) == 1:
        times, values = series[0].times, series[0].values
    else:
        times = Times(np.concatenate([p.times.t for p in series]), np.concatenate([p.times.tick for p in series]))
        values = np.concatenate([p.values for p in series])
    by_period: dict[int, list[int]] = defaultdict(list)
    for j, period in enumerate(every):
        by_period[period].append(j)
    for period, columns in by_period.items():
        keep = times.tick % period == 0
        if keep.all():
            index, rows = times.index(), values
        elif keep.any():
            index, rows = Times(times.t[keep], times.tick[keep]).index(), values[keep]
        else:
            continue
        if len(paths) == 1:
            scalars = rows[:, 0] if rows.shape[1] == 1 else rows
            rec.send_columns(paths[0], indexes=index, columns=rr.Scalars.columns(scalars=scalars))
            continue
        for j in columns:
            rec.send_columns(paths[j], indexes=index, columns=rr.Scalars.columns(scalars=np.ascontiguousarray(rows[:, j])))
