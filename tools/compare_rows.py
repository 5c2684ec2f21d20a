"""Compare two results folders (or results.csv files) row by row: every column
they share except wall times must be identical, for the same experiments.

Run:  .venv/bin/python tools/compare_rows.py OLD NEW [--ignore COL ...]
Exit code 0 when identical, 1 when not (the differences are printed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

KEY = ["scenario", "condition", "index"]


def read(p: str) -> pd.DataFrame:
    path = Path(p)
    return pd.read_csv(path / "results.csv" if path.is_dir() else path)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--ignore", nargs="*", default=["wall_time"], help="columns not compared")
    args = ap.parse_args()
    a, b = read(args.old), read(args.new)
    cols = [c for c in a.columns if c in b.columns and c not in args.ignore]
    only = sorted(set(a.columns) ^ set(b.columns))
    a = a.sort_values(KEY).reset_index(drop=True)
    b = b.sort_values(KEY).reset_index(drop=True)
    if not a[KEY].equals(b[KEY]):
        print(f"different experiments: {len(a)} rows vs {len(b)}")
        return 1
    bad = [c for c in cols if not a[c].equals(b[c])]
    print(f"{len(a)} rows, {len(cols)} shared columns compared; columns in one only: {only}")
    for c in bad:
        diff = a[c].ne(b[c]) & ~(a[c].isna() & b[c].isna())
        print(f"  {c}: {int(diff.sum())} rows differ, e.g. {a.loc[diff, KEY + [c]].head(3)}")
    print("identical" if not bad else f"{len(bad)} columns differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
