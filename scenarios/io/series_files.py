"""The series files of a run written as a stream: wide CSV per group and the long-form Parquet.

Both read the series a block of rows at a time (``scenarios.io.spool.read_rows``: from disk
for a spooled result), so writing a long run never holds all of its series, nor their text,
in memory. The bytes of the CSV files do not depend on the block size; the Parquet file's rows
are :func:`scenarios.io.results.tidy_table`'s, in row groups of ROW_GROUP rows.
"""

from __future__ import annotations

import csv
import os
import uuid
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from scenarios.io import names
from scenarios.io.spool import read_rows

__all__ = ["write_group_csv", "write_tidy", "atomic_stream", "ROWS_PER_WRITE", "ROW_GROUP", "COMPILED_CELLS"]

ROWS_PER_WRITE = 1 << 11  # CSV rows formatted at a time (~60 columns: ~4 MB of Python floats)
COMPILED_CELLS = 1 << 12  # values in a block from which the compiled formatter writes it
ROW_GROUP = 1 << 17  # long-form rows per Parquet row group (~4 MB of buffers)
_TIDY_SCHEMA = pa.schema([*((k, pa.dictionary(pa.int32(), pa.string())) for k in ("group", "quantity", "unit", "source")),
                          ("time_s", pa.float64()), ("value", pa.float64())])


def write_group_csv(fh, result, keys: list[str]) -> None:
    """One group's wide CSV, ROWS_PER_WRITE rows at a time (values as ``repr``: full precision).

    float64 blocks of at least COMPILED_CELLS (4096) values are formatted by
    :func:`scenarios.io.float_text.format_rows` (the text of ``repr``, compiled; a process that
    writes only small files never starts the JIT); any other block, or one holding a
    subnormal, by ``repr`` itself."""
    t = result.time_of(keys[0])
    w = csv.writer(fh, lineterminator="\n")
    w.writerow([names.TIME_COLUMN, *(names.column(k) for k in keys)])
    for start in range(0, t.size, ROWS_PER_WRITE):
        stop = min(t.size, start + ROWS_PER_WRITE)
        cols = [t[start:stop]] + [read_rows(result.series, k, start, stop) for k in keys]
        text = None
        if ((stop - start) * len(cols) >= COMPILED_CELLS and all(c.dtype == np.float64 for c in cols)
                and all(c.shape == (stop - start,) for c in cols)):
            from scenarios.io.float_text import format_rows  # numba: imported for a large block only
            text = format_rows(np.column_stack(cols))
        if text is None:
            w.writerows(zip(*(map(repr, c.tolist()) for c in cols)))
        else:
            fh.write(text)


def _tidy_row_group(result, pieces: list[tuple[str, int, int]]) -> pa.Table:
    """Long-form rows of the series slices ``pieces`` [(key, start, stop)] as one table."""
    labels = [(result.group_of(k), *names.describe(k)) for k, _, _ in pieces]
    counts = np.array([stop - start for _, start, stop in pieces])
    cols = {}
    for c, name in enumerate(("group", "quantity", "unit", "source")):
        values = list(dict.fromkeys(lab[c] for lab in labels))
        codes = np.repeat(np.array([values.index(lab[c]) for lab in labels], dtype=np.int32), counts)
        cols[name] = pa.DictionaryArray.from_arrays(pa.array(codes), pa.array(values, type=pa.string()))
    cols["time_s"] = pa.array(np.concatenate([result.time_of(k)[a:b] for k, a, b in pieces]))
    cols["value"] = pa.array(np.concatenate([read_rows(result.series, k, a, b) for k, a, b in pieces]))
    return pa.table(cols, schema=_TIDY_SCHEMA)


def write_tidy(fh, result) -> None:
    """:func:`scenarios.io.results.tidy_table` written in row groups of ROW_GROUP rows (never the whole table at once)."""
    # dictionary pages for the label columns only: with them on the float columns too the
    # writer's memory grows with the number of row groups (~0.8 MB each, measured)
    with pq.ParquetWriter(fh, _TIDY_SCHEMA, compression="zstd", use_dictionary=list(_TIDY_SCHEMA.names[:4])) as writer:
        pieces, rows = [], 0
        for key in result.series:
            n, start = result.time_of(key).size, 0
            while start < n:
                stop = min(n, start + ROW_GROUP - rows)
                pieces.append((key, start, stop))
                rows, start = rows + stop - start, stop
                if rows >= ROW_GROUP:
                    writer.write_table(_tidy_row_group(result, pieces))
                    pieces, rows = [], 0
        if pieces:
            writer.write_table(_tidy_row_group(result, pieces))


def atomic_stream(path: Path, write, *, binary: bool) -> None:
    """Stream a file through ``write(fh)`` into a temp file beside ``path``, then rename."""
    tmp = path.parent / f".{path.name}.{uuid.uuid4().hex}.tmp"
    try:
        with (open(tmp, "xb") if binary else open(tmp, "x", encoding="utf-8", newline="")) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
