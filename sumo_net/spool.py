"""A table written to disk in chunks as a run goes, and read back in chunks:
what keeps a long run's memory from growing with its duration.

Parquet when pyarrow is installed (compact and fast), CSV otherwise; either way
the reader yields pandas frames of at most ``rows`` rows, in the order written.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pandas as pd

try:  # optional: the [parquet] extra
    import pyarrow as pa
    import pyarrow.parquet as pq
except ImportError:  # pragma: no cover - CSV then
    pa = pq = None

#: Rows per chunk read back: ~5 MB of trajectory rows. At 250,000 the measures'
#: pass over an hour's table (string vehicle ids mapped to movements, masks)
#: added ~95 MB to the run's peak.
CHUNK_ROWS = 50_000


def spool_suffix() -> str:
    """The spool's file suffix on this installation."""
    return ".parquet" if pq is not None else ".csv"


class Spool:
    """Append-only table file: :meth:`append` frames of the same columns,
    :meth:`close` when done. ``dtypes`` are restored when reading back CSV;
    ``parquet``: the format (None: Parquet where pyarrow is installed)."""

    def __init__(self, path: Path, dtypes: dict | None = None, parquet: bool | None = None) -> None:
        self.path = Path(path)
        self.dtypes = dtypes or {}
        self.parquet = pq is not None if parquet is None else parquet
        if self.parquet and pq is None:
            raise RuntimeError("Parquet tables need pyarrow (pip install -e '.[parquet]')")
        self.rows = 0
        self._writer = None
        self._started = False

    def append(self, df: pd.DataFrame) -> None:
        if df.empty:
            return
        if self.parquet:
            table = pa.Table.from_pandas(df, preserve_index=False)
            if self._writer is None:
                self._writer = pq.ParquetWriter(self.path, table.schema)
            self._writer.write_table(table)
        else:
            df.to_csv(
                self.path, mode="a" if self._started else "w", header=not self._started, index=False
            )
        self._started = True
        self.rows += len(df)

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None


def read_chunks(
    path: Path, dtypes: dict | None = None, rows: int = CHUNK_ROWS
) -> Iterator[pd.DataFrame]:
    """The frames of a spool file, in order, at most ``rows`` rows each (none
    when the file does not exist: nothing was written)."""
    path = Path(path)
    if not path.is_file():
        return
    if path.suffix == ".parquet":
        for batch in pq.ParquetFile(path).iter_batches(batch_size=rows):
            yield batch.to_pandas()
    else:
        yield from pd.read_csv(path, chunksize=rows, dtype=dtypes or None)


def read_grouped(
    path: Path, key: str, dtypes: dict | None = None, rows: int = CHUNK_ROWS
) -> Iterator[pd.DataFrame]:
    """:func:`read_chunks` with no run of equal ``key`` values split between two
    frames (rows written in ``key`` order, e.g. a time step's samples): each
    frame's last run is held back and starts the next frame."""
    held: pd.DataFrame | None = None
    for df in read_chunks(path, dtypes, rows):
        if held is not None:
            df = pd.concat([held, df], ignore_index=True)
        if df.empty:
            continue
        last = df[key].iat[-1]
        tail = (df[key] == last).to_numpy()
        cut = len(df) - int(tail[::-1].argmin()) if not tail.all() else 0
        held = df.iloc[cut:].reset_index(drop=True)
        if cut:
            yield df.iloc[:cut].reset_index(drop=True)
    if held is not None and len(held):
        yield held
