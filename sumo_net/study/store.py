"""The results store of sweeps: one JSON row per experiment and condition,
written atomically, and their consolidation into ``results.csv``.

Layout (``out``): ``rows/<scenario>/<condition>/<index>.json``; a run's
collisions and people touched, when it had any,
``events/<scenario>/<condition>/<index>.<table>.csv`` (consolidated into
``collisions.csv`` and ``people_hits.csv`` beside ``results.csv``); with
``outputs.trajectories`` also ``trajectories/<scenario>/<condition>/<index>.csv.gz``.
A file is written to a temporary name and renamed, so a sweep killed at any point
leaves only complete files.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
from pathlib import Path

import pandas as pd

from .experiment import Outcome

log = logging.getLogger(__name__)
#: what every stored row holds (a file without them is not a row)
ROW_KEYS = ("scenario", "condition", "index")
#: the event tables a sweep keeps per run and consolidates (Outcome.events)
EVENT_TABLES = ("collisions", "people_hits")


def row_path(out: Path, scenario: str, condition: str, index: int) -> Path:
    return out / "rows" / scenario / condition / f"{index:06d}.json"


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        # mkstemp makes 0600; the outputs beside it are the umask's (0644)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def read_row(path: Path) -> dict | None:
    """A stored row, or None (with a warning naming the file) when the file is
    not one: unreadable, not JSON, or without scenario, condition and index."""
    try:
        row = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        log.warning("%s is not a stored row (%s); it is ignored", path, exc)
        return None
    if not isinstance(row, dict) or any(k not in row for k in ROW_KEYS):
        log.warning("%s is not a stored row (no %s); it is ignored", path, ", ".join(ROW_KEYS))
        return None
    return row


def row_state(path: Path, fingerprint: str) -> str:
    """What a sweep finds at a row's place: "missing", "done" (a valid row of
    the same inputs that did not fail), "failed", "stale" (other inputs, or
    stored before rows carried a fingerprint) or "invalid" (not a row)."""
    if not path.is_file():
        return "missing"
    row = read_row(path)
    if row is None:
        return "invalid"
    if row.get("fingerprint") != fingerprint:
        return "stale"
    return "failed" if row.get("error") else "done"


def _event_paths(out: Path, scenario: str, condition: str, index: int) -> list[Path]:
    folder = out / "events" / scenario / condition
    return [folder / f"{index:06d}.{name}.csv" for name in EVENT_TABLES]


def store_outcome(out: Path, outcome: Outcome) -> None:
    """Store one finished experiment: its trajectories and events first (when
    it has them; an earlier run's events of the same row are removed), then
    the row, so that a stored row always has its trajectories and events."""
    row = outcome.row
    paths = _event_paths(out, row["scenario"], row["condition"], row["index"])
    for name, path in zip(EVENT_TABLES, paths, strict=True):
        table = outcome.events.get(name)
        if table is not None and len(table):
            write_atomic(path, table.to_csv(index=False))
        else:
            path.unlink(missing_ok=True)
    if outcome.trajectories is not None:
        name = f"{row['index']:06d}.csv.gz"
        path = out / "trajectories" / row["scenario"] / row["condition"] / name
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".tmp-{name}")
        outcome.trajectories.to_csv(tmp, index=False, compression="gzip")
        os.replace(tmp, path)
    write_atomic(
        row_path(out, row["scenario"], row["condition"], row["index"]),
        json.dumps(row, sort_keys=True, default=str),
    )


def load_rows(out: Path) -> pd.DataFrame:
    """All stored rows of ``out`` as one table (sorted)."""
    files = sorted((Path(out) / "rows").glob("*/*/*.json"))
    rows = [r for r in (read_row(f) for f in files) if r is not None]
    if not rows:
        return pd.DataFrame()
    df = pd.DataFrame(rows)
    return df.sort_values(["scenario", "condition", "index"], kind="stable").reset_index(drop=True)


def consolidate(out: Path) -> Path | None:
    """Rebuild ``results.csv`` from the rows, and ``collisions.csv`` and
    ``people_hits.csv`` from the stored events of those rows (each event with
    its row's scenario, condition and index; no file when no run had any),
    atomically."""
    df = load_rows(out)
    if df.empty:
        return None
    path = Path(out) / "results.csv"
    write_atomic(path, df.to_csv(index=False))
    keys = list(df[list(ROW_KEYS)].itertuples(index=False, name=None))
    for i, name in enumerate(EVENT_TABLES):
        _gather(Path(out) / f"{name}.csv", [(k, _event_paths(Path(out), *k)[i]) for k in keys])
    return path


def _gather(target: Path, sources: list[tuple[tuple, Path]]) -> None:
    """One table at ``target`` of the event files among ``sources`` ((row
    keys, path)) that exist, each row led by its run's keys; none: no file."""
    found = [(k, f) for k, f in sources if f.is_file()]
    if not found:
        target.unlink(missing_ok=True)
        return
    parts = []
    for k, f in found:
        part = pd.read_csv(f)
        for pos, (key, value) in enumerate(zip(ROW_KEYS, k, strict=True)):
            part.insert(pos, key, value)
        parts.append(part)
    write_atomic(target, pd.concat(parts, ignore_index=True).to_csv(index=False))
