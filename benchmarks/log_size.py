"""Size of a run log per simulated minute, and where it goes (issue 10: at most 10 MB per minute).

Run: python benchmarks/log_size.py RUN.rrd [RUN.rrd ...]
     (make one with: fsm-balance run configs/hand_on_table.yaml --headless --duration 60 --log RUN.rrd)

The simulated span is the log's last ``sim_time``. Each group of entities is written alone to a
temporary .rrd (rerun's own encoder, LZ4, as the recorder writes), so the shares are on-disk
sizes; the groups add up to about the file. Also printed per group: rows (one row id and one
time per row, ~20 bytes compressed, whatever the values), and the series kept at every tick (the
report's signals: the columns of the packed entity, ``/full_rate``).
"""

from __future__ import annotations

import argparse
import os
import tempfile
from collections import defaultdict
from pathlib import Path

import pyarrow as pa
from rerun.chunk import RrdReader

from fsm_balance.log.reader import NAMES, PACKED

SIM_TIME = "sim_time"


def breakdown(path: Path) -> None:
    rows: dict[str, int] = defaultdict(int)
    packed: set[str] = set()  # the series names of the packed entity (every tick)
    t_end = 0.0
    for chunk in RrdReader(str(path)).stream().filter(is_static=False).to_chunks():
        rb = chunk.to_record_batch()
        entity = str(chunk.entity_path)
        rows["/" + entity.strip("/").split("/")[0]] += rb.num_rows
        if entity == PACKED and NAMES in rb.schema.names:
            packed.update(n for names in rb.column(NAMES).to_pylist() for n in names or [])
        if SIM_TIME in rb.schema.names and rb.num_rows:
            t_end = max(t_end, rb.column(SIM_TIME).cast(pa.int64()).to_numpy().max() * 1e-9)
    minutes = t_end / 60.0
    size = path.stat().st_size
    total_rows = sum(rows.values())
    print(f"{path}: {size / 1e6:.2f} MB over {t_end:.1f} s simulated = {size / 1e6 / minutes:.2f} MB per simulated minute; "
          f"{total_rows / minutes:.0f} rows per minute, {len(packed)} series at every tick in {PACKED}")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "group.rrd")
        for group in sorted(rows, key=lambda g: -rows[g]):
            RrdReader(str(path)).stream().filter(content=f"{group}/**").write_rrd(out, application_id="size", recording_id="size")
            part = os.path.getsize(out)
            print(f"  {group:14s} {part / 1e6 / minutes:7.2f} MB/min {100 * part / size:5.1f} %   {rows[group] / minutes:9.0f} rows/min")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("logs", nargs="+", type=Path)
    for path in parser.parse_args().logs:
        breakdown(path)


if __name__ == "__main__":
    main()
