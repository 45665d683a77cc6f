"""``DIR/rows.jsonl``: one JSON object per finished run, appended and flushed as it finishes.

Each line is a :data:`~fsm_balance.sweep.runs.Row` (``overrides``, ``summary``, ``config``,
``duration``, ``rerun``, and ``error`` when the run failed). A sweep interrupted with Ctrl-C keeps
every finished line; re-running the same sweep on the same DIR reads them back and skips their
runs (``retry_errors`` re-runs the rows that failed). A truncated last line (a kill mid-write) is
ignored.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import IO

from fsm_balance.sweep.runs import Row, RunSpec

ROWS = "rows.jsonl"


def row_key(row: Row) -> str:
    return json.dumps([row["config"], list(row["overrides"]), row["duration"]])


class Store:
    """The rows of one sweep directory, by run identity (:meth:`RunSpec.key`)."""

    def __init__(self, directory: Path, retry_errors: bool = False) -> None:
        self.directory = Path(directory)
        self.path = self.directory / ROWS
        self.rows: dict[str, Row] = {}
        if self.path.is_file():
            for line in self.path.read_text().splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if retry_errors and "error" in row:
                    continue
                self.rows[row_key(row)] = row
        self._file: IO[str] | None = None

    def get(self, spec: RunSpec) -> Row | None:
        return self.rows.get(spec.key())

    def append(self, row: Row) -> None:
        """Write ``row`` as one line and flush it to disk."""
        if self._file is None:
            self.directory.mkdir(parents=True, exist_ok=True)
            self._file = self.path.open("a")
        self._file.write(json.dumps(row, default=float) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.rows[row_key(row)] = row

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def read_rows(directory: Path) -> list[Row]:
    """Every row of ``directory`` (the last one of each run identity), in file order."""
    return list(Store(directory).rows.values())
