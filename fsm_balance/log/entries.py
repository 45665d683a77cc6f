"""Buffer whatever ``ctl.logger`` holds, by name, and send it with rerun's column API.

In a rerun file a row costs ~20 bytes whatever its values (a row id and the time) plus 8 bytes a
value, so rows are shared: each :class:`~fsm_balance.telemetry.LogEntry` is one entity
``/<name>`` (a labelled entry a multi-line entity, its labels the static ``SeriesLines`` names; an
unlabelled vector a multi-line entity; a scalar a series), and the series kept at every tick
(:class:`~fsm_balance.log.rates.Rates`: the report's signals, ``log.full_rate``) are the columns
of one entity, :data:`~fsm_balance.log.reader.PACKED`, named by their flat-layout paths
(``com/error/x``): one row a tick for all of them. An entry whose labels are split (``force``: z
at every tick) has its other labels in its own entity, at its own period. An unlabelled vector
kept at every tick keeps its own entity (one row a tick already). The reader gives every series
back by its flat name (:mod:`fsm_balance.log.reader`).

Entries sampled on the same ticks (the fastest of their parts) share a :class:`Table`: one row per
sampled tick of numpy floats, the getters called in order, nothing sent until the table holds
``capacity`` rows, so a decimated table covers a longer span per chunk (every rerun chunk costs ~1
kB of schema).

Layout changes (``ctl.logger.version`` moved, or a new controller): the current tables are
closed and kept until the next flush, new ones are laid out from the entries that exist now. An
entry that appears starts its series there, one that goes stops it; the packed entity's names
are logged again at the first row of a layout whose packed series differ. At a flush an entity's
rows from every table it was in are concatenated into one send job (``rr.send_columns``, ~0.2
ms of CPU per entity: the recorder spreads the jobs over the next ticks). A getter that returns
None leaves a gap (no row; in the packed entity :data:`~fsm_balance.log.reader.ABSENT` cells);
NaN values are written as NaN. Scalar series are on the ``sim_time`` timeline only (the tick
index is ``sim_time / dt``; a second timeline would cost ~15 % of the file).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import partial

import numpy as np
import rerun as rr

from fsm_balance.log.rates import EntryLayout, Rates
from fsm_balance.log.reader import ABSENT, PACKED
from fsm_balance.telemetry import LogEntry, Logger, TelemetryError

SIM_TIME = "sim_time"  # duration timeline [s]
TICK = "tick"  # sequence timeline (events and the 3D view)

Key = tuple[str, tuple[str, ...], int]  # (name, labels, size): one series across layouts
Job = Callable[[rr.RecordingStream], None]  # sends buffered rows (copies) to a recording


def entity(*parts: str) -> str:
    """An entity path from raw name parts (escaped: names may hold any character)."""
    return "/" + "/".join(rr.escape_entity_path_part(str(p)) for p in parts)


def entry_path(entry: LogEntry) -> str:
    """The entity of an entry (its own: the values not packed)."""
    return entity(*(p for p in entry.name.split("/") if p))


def flat_name(entry: LogEntry, index: int) -> str:
    """The flat-layout path (no leading "/") of value ``index`` of ``entry``: ``<name>/<label>`` or ``<name>``."""
    path = entry_path(entry)
    return (f"{path}/{rr.escape_entity_path_part(entry.labels[index])}" if entry.labels else path)[1:]


def key_of(entry: LogEntry) -> Key:
    return entry.name, entry.labels, entry.size


@dataclass(frozen=True)
class Slot:
    """Where an entry's values sit in its table's rows."""

    entry: LogEntry
    column: int  # the entry's position in the table (its presence flag)
    offset: int  # first value column
    size: int
    layout: EntryLayout


class Table:
    """Rows of the entries sampled on the same ticks, since the layout they belong to began."""

    def __init__(self, entries: list[tuple[LogEntry, EntryLayout]], every: int, capacity: int) -> None:
        self.every = every  # [ticks] between samples
        self.capacity = capacity  # rows at which the table is due for a flush
        self.slots: list[Slot] = []
        offset = 0
        for i, (e, layout) in enumerate(entries):
            self.slots.append(Slot(e, i, offset, e.size, layout))
            offset += e.size
        self._calls = [(s.entry.getter, s.column, s.offset, s.size) for s in self.slots]
        packed = [(s, i) for s in self.slots for i in s.layout.packed]
        self.packed = np.array([s.offset + i for s, i in packed], dtype=np.intp)  # value columns of the packed entity
        self.packed_of = np.array([s.column for s, _i in packed], dtype=np.intp)  # their entries' presence flags
        self.packed_names = tuple(flat_name(s.entry, i) for s, i in packed)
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
        """The rows of ``slot``'s own entity (copies): the sampled ticks of its period where its entry
        had a value; ``times``: those of every row."""
        n = self.n
        keep = self.present[:n, slot.column]
        if slot.layout.every > 1:
            keep = keep & (self.tick[:n] % slot.layout.every == 0)
        values = self.values[:n, slot.offset:slot.offset + slot.size][:, list(slot.layout.own)]
        if keep.all():
            return Part(times, values)
        return Part(Times(self.t[:n][keep], self.tick[:n][keep]), values[keep])

    def packed_rows(self) -> np.ndarray:
        """(rows, packed series) of the packed entity (a copy), ABSENT where the entry had no value."""
        values = self.values[:self.n][:, self.packed]
        values[~self.present[:self.n][:, self.packed_of]] = ABSENT
        return values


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


@dataclass(frozen=True)
class Own:
    """An entry's own entity: its path and, for a labelled entry, the labels of its columns."""

    path: str
    names: tuple[str, ...] | None


class EntryLog:
    """The log entries of the controller being recorded, laid out into tables and flushed."""

    def __init__(self, rates: Rates, capacity: int) -> None:
        self.rates = rates
        self.capacity = capacity  # rows of a table's chunk
        self.version: tuple[int, int] | None = None  # (id of the logger, its version) of the current layout
        self.tables: list[Table] = []  # the current layout
        self.closed: list[Table] = []  # earlier layouts with rows not flushed yet
        self.entities: dict[Key, Own] = {}  # every entry seen with values of its own: its entity
        self.packed_names: tuple[str, ...] = ()  # the packed entity's series names, as last sent
        self._named: set[str] = set()  # own entities whose names were sent
        self._seen: dict[str, None] = {}  # every entry name logged so far, in order

    def follow(self, logger: Logger) -> None:
        """Lay out the tables again when the set of entries changed."""
        version = (id(logger), logger.version)
        if version == self.version:
            return
        self.version = version
        self.closed += [tab for tab in self.tables if tab.n]
        groups: dict[int, list[tuple[LogEntry, EntryLayout]]] = defaultdict(list)
        for e in logger.entries():
            layout = self.rates.layout(e)
            groups[layout.first].append((e, layout))
            self._seen[e.name] = None
            if layout.own:
                names = tuple(e.labels[i] for i in layout.own) if e.labels else None
                self.entities.setdefault(key_of(e), Own(entry_path(e), names))
        self.tables = [Table(entries, every, self.capacity) for every, entries in groups.items()]

    def sample(self, t: float, tick: int) -> None:
        for table in self.tables:
            if tick % table.every == 0:
                table.sample(t, tick)

    def take(self, every_table: bool = False) -> list[Job]:
        """Send jobs (one per entity) for the tables that hold ``capacity`` rows, the closed ones,
        and with ``every_table`` all of them; those tables emptied."""
        tables = self.closed + [tab for tab in self.tables if tab.n and (every_table or tab.n >= tab.capacity)]
        parts: dict[Key, list[Part]] = defaultdict(list)
        jobs: list[Job] = []
        for table in tables:
            times = Times(table.t[:table.n].copy(), table.tick[:table.n].copy())
            for slot in table.slots:
                if slot.layout.own:
                    part = table.rows(slot, times)
                    if len(part.values):
                        parts[key_of(slot.entry)].append(part)
            if len(table.packed):
                names = table.packed_names if table.packed_names != self.packed_names else None
                self.packed_names = table.packed_names
                jobs.append(partial(_send_packed, names=names, part=Part(times, table.packed_rows())))
            table.n = 0
        self.closed = []
        for key, series in parts.items():
            own = self.entities[key]
            jobs.append(partial(_send, own=own, series=series, named=own.path in self._named))
            self._named.add(own.path)
        return jobs

    def names(self) -> Iterable[str]:
        """Every entry name logged so far."""
        return iter(self._seen)


def _send(rec: rr.RecordingStream, *, own: Own, series: list[Part], named: bool) -> None:
    """One entry's rows (from one or more layouts) to its entity; its labels first if not ``named`` yet."""
    if not named and own.names is not None:
        rec.log(own.path, rr.SeriesLines(names=list(own.names)), static=True)
    if len(series) == 1:
        times, values = series[0].times, series[0].values
    else:
        times = Times(np.concatenate([p.times.t for p in series]), np.concatenate([p.times.tick for p in series]))
        values = np.concatenate([p.values for p in series])
    scalars = values[:, 0] if values.shape[1] == 1 and own.names is None else values
    rec.send_columns(own.path, indexes=times.index(), columns=rr.Scalars.columns(scalars=scalars))


def _send_packed(rec: rr.RecordingStream, *, names: tuple[str, ...] | None, part: Part) -> None:
    """A table's packed rows; with ``names``, the layout's series names at its first row first."""
    if names is not None:
        index = [rr.TimeColumn(SIM_TIME, duration=part.times.t[:1])]
        rec.send_columns(PACKED, indexes=index, columns=rr.SeriesLines.columns(names=list(names)).partition([len(names)]))
    rec.send_columns(PACKED, indexes=part.times.index(), columns=rr.Scalars.columns(scalars=part.values))
