"""Series held on disk while a long run is scored and written: memory flat in simulated time.

A :class:`SeriesSpool` is a read-only mapping ``{series key: (N,) float64}`` like the plain
dict a :class:`~scenarios.io.results.ScenarioResult` usually holds. Columns are either held
(``put``: an array already in memory, e.g. a view into the lab log; not copied) or spooled
(``append``: values written segment by segment to a raw float64 file in a private temporary
directory, removed with the spool). ``spool[key]`` reads a whole column back; ``read(key,
start, stop)`` a slice of it, which is how the writers stream it to CSV / Parquet. Key order
is the order of first ``put`` / ``append``. Pickled, a spool becomes a plain dict.

Appended values wait in memory until all waiting ones exceed :data:`BUFFER_BYTES` (then all
go to their files): a short run's series never touch the disk, a long run's memory stays
bounded by that budget.
"""

from __future__ import annotations

import shutil
import tempfile
import weakref
from collections.abc import Mapping
from pathlib import Path

import numpy as np

__all__ = ["SeriesSpool", "read_rows", "BUFFER_BYTES"]

_ITEM = np.dtype(np.float64).itemsize
BUFFER_BYTES = 8 << 20  # appended values held in memory before they are written out


class SeriesSpool(Mapping):
    """{key: (N_key,) float64 series}, held in memory or spooled to a temporary file."""

    def __init__(self) -> None:
        self._dir = Path(tempfile.mkdtemp(prefix="ctwin-series-"))
        self._cleanup = weakref.finalize(self, shutil.rmtree, str(self._dir), True)
        self._held: dict[str, np.ndarray] = {}
        self._files: dict[str, tuple[Path, int]] = {}  # key -> (file, samples appended)
        self._waiting: dict[str, list[np.ndarray]] = {}  # key -> appended blocks not yet in the file
        self._waiting_bytes = 0
        self._order: dict[str, None] = {}

    def put(self, key: str, values) -> None:
        """Hold ``values`` (N,) as series ``key`` (a float64 array is kept as it is, not copied)."""
        if key in self._order:
            raise ValueError(f"series {key!r} is already in the spool")
        self._held[key] = np.asarray(values, dtype=float)
        self._order[key] = None

    def append(self, key: str, values) -> None:
        """Append ``values`` (M,) to series ``key`` on disk (created by its first append; a series
        held by ``put`` is replaced by it, keeping its place in the order, as a dict item would be)."""
        self._held.pop(key, None)
        v = np.ascontiguousarray(values, dtype=np.float64)
        if v.ndim != 1:
            raise ValueError(f"series {key!r}: values must have shape (M,), got {v.shape}")
        path, n = self._files.get(key, (self._dir / f"{len(self._files)}.f64", 0))
        self._waiting.setdefault(key, []).append(v.copy())
        self._waiting_bytes += v.nbytes
        self._files[key] = (path, n + v.size)
        self._order[key] = None
        if self._waiting_bytes > BUFFER_BYTES:
            for k in list(self._waiting):
                self._write_out(k)

    def _write_out(self, key: str) -> None:
        """Append the waiting blocks of series ``key`` to its file."""
        blocks = self._waiting.pop(key, [])
        if blocks:
            with open(self._files[key][0], "ab") as fh:
                for b in blocks:
                    b.tofile(fh)
                    self._waiting_bytes -= b.nbytes

    def size(self, key: str) -> int:
        """Number of samples of series ``key``."""
        if key in self._held:
            return self._held[key].size
        return self._files[key][1]

    def read(self, key: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Samples [start, stop) of series ``key`` (a view of a held column, else read from disk)."""
        if key in self._held:
            return self._held[key][start:stop]
        path, n = self._files[key]
        stop = n if stop is None else min(stop, n)
        if stop <= start:
            return np.zeros(0)
        blocks = self._waiting.get(key)
        if blocks is not None and blocks[0].size == n:   # all of it in memory, as one block
            return blocks[0][start:stop].copy()
        if blocks is not None and not path.exists():    # all in memory: join the blocks once
            self._waiting[key] = [np.concatenate(blocks)]
            return self._waiting[key][0][start:stop].copy()
        self._write_out(key)
        return np.fromfile(path, dtype=np.float64, count=stop - start, offset=start * _ITEM)

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self._order:
            raise KeyError(key)
        return self.read(key)

    def __iter__(self):
        return iter(self._order)

    def __len__(self) -> int:
        return len(self._order)

    def __reduce__(self):
        return dict, (dict(self.items()),)

    def close(self) -> None:
        """Delete the spooled files now (the spool is empty afterwards)."""
        self._cleanup()
        self._held.clear()
        self._files.clear()
        self._waiting.clear()
        self._waiting_bytes = 0
        self._order.clear()


def read_rows(series: Mapping, key: str, start: int, stop: int) -> np.ndarray:
    """Samples [start, stop) of ``series[key]``, read from disk only for that slice if spooled."""
    if isinstance(series, SeriesSpool):
        return series.read(key, start, stop)
    return series[key][start:stop]
