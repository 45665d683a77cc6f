"""Read a run's ``.rrd`` back as numpy: scalar series, text log entries, static documents.

``read_scalars(path, "/com/error/x")`` and ``read_events(path)`` read one thing from a file;
:class:`RunLog` reads the whole file once (the report reads dozens of series). Times are the
``sim_time`` timeline in seconds. A series logged in several chunks (one per flush) comes back
concatenated and sorted by time. The entity layout is documented in
:mod:`fsm_balance.log.recorder`.

Series are read by the names of the flat layout (one entity per label: ``/com/error/x``), whatever
entity carries them (:mod:`fsm_balance.log.entries`):

- a labelled entry is one multi-line entity (``/com/measured``) whose static ``SeriesLines``
  names are its labels: column ``x`` reads as ``/com/measured/x``;
- the series kept at every tick are columns of :data:`PACKED`, named by their flat entity paths
  (``com/error/x``) in ``SeriesLines`` names logged at the time of each layout (temporal: the set
  changes when entries come and go); a cell whose entry had no value that tick holds :data:`ABSENT`
  (a NaN with its own bit pattern, so a NaN value stays a NaN sample) and is no sample.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr
from rerun.chunk import RrdReader

from fsm_balance.errors import FsmBalanceError

SIM_TIME = "sim_time"
SCALARS = "Scalars:scalars"
NAMES = "SeriesLines:names"
TEXT = "TextLog:text"
LEVEL = "TextLog:level"
DOCUMENT = "TextDocument:text"
PACKED = "/full_rate"  # the entity of every series kept at every tick (one row a tick for all)
_ABSENT_BITS = np.uint64(0x7FF8_0000_AB5E_0000)  # a quiet NaN with a payload no computation produces
ABSENT = float(np.array([_ABSENT_BITS]).view(np.float64)[0])  # a packed cell without a sample

Event = tuple[float, str, str]  # (t [s], level, text)
Part = tuple[np.ndarray, np.ndarray]  # (t [s] (n,), values (n, channels))


def is_absent(values: np.ndarray) -> np.ndarray:
    """Where float64 ``values`` hold :data:`ABSENT` (not any NaN)."""
    return np.ascontiguousarray(values, dtype=np.float64).view(np.uint64) == _ABSENT_BITS


class LogError(FsmBalanceError):
    """A run log cannot be read, or lacks what was asked for."""


def _entity(path: str) -> str:
    """``com/error/x`` or ``/com/error/x`` → ``/com/error/x``."""
    return "/" + str(path).strip("/")


def _stream(path: Path) -> Any:
    path = Path(path)
    if not path.is_file():
        raise LogError(f"no run log at {path}")
    try:
        return RrdReader(str(path)).stream()
    except Exception as exc:  # rerun raises plain ValueError/RuntimeError on a damaged file
        raise LogError(f"{path}: not a readable rerun log ({exc})") from None


def _times(rb: pa.RecordBatch) -> np.ndarray:
    """The sim_time column [s] (duration[ns])."""
    if SIM_TIME not in rb.schema.names:
        raise LogError(f"a chunk has no '{SIM_TIME}' timeline (not an fsm_balance log?)")
    return rb.column(SIM_TIME).cast(pa.int64()).to_numpy(zero_copy_only=False) * 1e-9


def _scalar_rows(rb: pa.RecordBatch, fill: float = np.nan) -> np.ndarray:
    """The Scalars column as (rows, channels); the cells a shorter row lacks hold ``fill``."""
    col = rb.column(SCALARS)
    n = len(col)
    if n == 0:
        return np.zeros((0, 1))
    flat = col.flatten().to_numpy(zero_copy_only=False).astype(float)
    lengths = col.value_lengths().fill_null(0).to_numpy(zero_copy_only=False)
    width = int(lengths.max())
    if np.all(lengths == width):
        return flat.reshape(n, width)
    out = np.full((n, max(width, 1)), fill)  # rows of different widths (chunks compacted by `rerun rrd optimize`)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    for i, (start, length) in enumerate(zip(starts, lengths)):
        out[i, :length] = flat[start:start + length]
    return out


def _texts(rb: pa.RecordBatch) -> list[Event]:
    t = _times(rb)
    texts = rb.column(TEXT).to_pylist()
    levels = rb.column(LEVEL).to_pylist() if LEVEL in rb.schema.names else [None] * len(texts)
    return [(float(ti), (lv[0] if lv else "INFO"), (tx[0] if tx else "")) for ti, lv, tx in zip(t, levels, texts)]


def _series(parts: list[Part], entity: str) -> tuple[np.ndarray, np.ndarray]:
    if not parts:
        raise LogError(f"no scalar series '{entity}' in the log")
    t = np.concatenate([p[0] for p in parts])
    width = max(p[1].shape[1] for p in parts)  # a vector signal may change size (a contact added): NaN-padded
    values = np.concatenate([np.pad(v, ((0, 0), (0, width - v.shape[1])), constant_values=np.nan) for _t, v in parts])
    order = np.argsort(t, kind="stable")
    t, values = t[order], values[order]
    return t, (values[:, 0] if values.shape[1] == 1 else values)


class _Series:
    """Scalar chunks and the series names they carry, gathered, then split into the flat layout's series."""

    def __init__(self) -> None:
        self.rows: dict[str, list[Part]] = defaultdict(list)  # by entity, as logged
        self.labels: dict[str, list[str]] = {}  # static SeriesLines names by entity: its columns
        self.packed_names: list[tuple[np.ndarray, list[list[str]]]] = []  # (t [s], names) of PACKED's layouts

    def add(self, entity: str, is_static: bool, rb: pa.RecordBatch) -> None:
        names = rb.schema.names
        if NAMES in names:
            column = rb.column(NAMES).to_pylist()
            if is_static:
                if column and column[-1]:
                    self.labels[entity] = list(column[-1])
            elif entity == PACKED and SIM_TIME in names:
                logged = np.array([n is not None for n in column], dtype=bool)  # a compacted chunk: rows of other components
                self.packed_names.append((_times(rb)[logged], [list(n) for n in column if n is not None]))
        if not is_static and SCALARS in names and SIM_TIME in names:
            self.rows[entity].append((_times(rb), _scalar_rows(rb, ABSENT if entity == PACKED else np.nan)))

    def series(self) -> dict[str, list[Part]]:
        """Every series by its flat entity path: packed columns and labelled columns split out."""
        out: dict[str, list[Part]] = defaultdict(list)
        for entity, parts in self.rows.items():
            if entity == PACKED:
                self._unpack(parts, out)
            elif entity in self.labels:
                for j, label in enumerate(self.labels[entity]):
                    name = f"{entity}/{rr.escape_entity_path_part(label)}"
                    out[name] += [(t, v[:, j:j + 1]) for t, v in parts if v.shape[1] > j]
            else:
                out[entity] += parts
        return {name: ps for name, ps in out.items() if any(len(t) for t, _v in ps)}  # a series never sampled is none

    def _unpack(self, parts: list[Part], out: dict[str, list[Part]]) -> None:
        """PACKED's rows by column: each row under the names of the layout it was logged in."""
        if not self.packed_names:
            raise LogError(f"'{PACKED}' has rows but no series names")
        t_names = np.concatenate([t for t, _n in self.packed_names])
        names = [n for _t, ns in self.packed_names for n in ns]
        order = np.argsort(t_names, kind="stable")
        t_names, names = t_names[order], [names[i] for i in order]
        for t, v in parts:
            layout = np.searchsorted(t_names, t, side="right") - 1
            for k in np.unique(layout):
                if k < 0:
                    raise LogError(f"'{PACKED}' has rows before its first series names")
                rows = layout == k
                for j, name in enumerate(names[k][:v.shape[1]]):
                    values = v[rows, j]
                    keep = ~is_absent(values)
                    if keep.any():
                        out["/" + name].append((t[rows][keep], values[keep][:, None]))


def read_scalars(path: Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(t [s] (n,), values (n,) or (n, channels)) of one scalar series, sorted by time.

    A multi-line entity whose line count changed during the run comes back NaN-padded to the largest."""
    entity = _entity(entity)
    parent = entity.rsplit("/", 1)[0] or "/"
    gathered = _Series()
    for chunk in _stream(path).filter(content=[entity, parent, PACKED], components=[SCALARS, NAMES]).to_chunks():
        gathered.add(str(chunk.entity_path), chunk.is_static, chunk.to_record_batch())
    return _series(gathered.series().get(entity, []), entity)


def read_events(path: Path, entity: str = "/**") -> list[Event]:
    """Text log entries ``(t [s], level, text)`` under ``entity`` (an entity filter; all by default), by time."""
    out: list[Event] = []
    for chunk in _stream(path).filter(content=entity, is_static=False, components=[TEXT, LEVEL]).to_chunks():
        rb = chunk.to_record_batch()
        if TEXT in rb.schema.names:
            out.extend(_texts(rb))
    out.sort(key=lambda e: e[0])
    return out


class RunLog:
    """A whole run log, read once: scalar series, text logs and static documents by entity."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        gathered = _Series()
        self._texts: dict[str, list[Event]] = defaultdict(list)
        self._documents: dict[str, str] = {}
        self._cache: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for chunk in _stream(self.path).to_chunks():
            rb = chunk.to_record_batch()
            names = rb.schema.names
            entity = str(chunk.entity_path)
            gathered.add(entity, chunk.is_static, rb)
            if chunk.is_static:
                if DOCUMENT in names:
                    docs = rb.column(DOCUMENT).to_pylist()
                    if docs and docs[-1]:
                        self._documents[entity] = docs[-1][0]
                continue
            if TEXT in names and SIM_TIME in names:
                self._texts[entity].extend(_texts(rb))
        self._scalars = gathered.series()

    def entities(self, prefix: str = "/") -> list[str]:
        """Scalar series under ``prefix`` (flat layout names), sorted."""
        prefix = _entity(prefix)
        return sorted(e for e in self._scalars if e == prefix or e.startswith(prefix.rstrip("/") + "/"))

    def has(self, entity: str) -> bool:
        return _entity(entity) in self._scalars

    def scalars(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        """Like :func:`read_scalars`."""
        entity = _entity(entity)
        if entity not in self._cache:
            self._cache[entity] = _series(self._scalars.get(entity, []), entity)
        return self._cache[entity]

    def events(self, entity: str | None = None) -> list[Event]:
        """Text log entries of one entity (all entities when None), by time."""
        if entity is None:
            out = [e for events in self._texts.values() for e in events]
        else:
            out = list(self._texts.get(_entity(entity), []))
        out.sort(key=lambda e: e[0])
        return out

    def document(self, entity: str) -> str | None:
        return self._documents.get(_entity(entity))

    def json(self, entity: str) -> dict[str, Any] | None:
        text = self.document(entity)
        return json.loads(text) if text else None

    @property
    def metadata(self) -> dict[str, Any]:
        """``/meta/run`` (written when the run starts)."""
        meta = self.json("/meta/run")
        if meta is None:
            raise LogError(f"{self.path}: no /meta/run document (not an fsm_balance run log?)")
        return meta

    @property
    def summary(self) -> dict[str, Any] | None:
        """``/meta/summary`` (written at close; None when the run did not end cleanly)."""
        return self.json("/meta/summary")
