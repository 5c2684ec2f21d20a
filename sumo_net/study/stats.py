"""Summaries over repeated runs: a mean and its 95 % interval."""

from __future__ import annotations

import math

import pandas as pd


def value_cell(v: float, fmt: str = ".1f") -> str:
    """A table cell: ``v`` formatted, ``n/a`` when unknown (NaN)."""
    return "n/a" if v != v else format(v, fmt)


def interval(x: pd.Series) -> tuple[float, float]:
    """Mean and the half width of its 95 % interval over the values of ``x``
    (normal approximation, 1.96 standard errors; the half width is NaN with
    fewer than two values, both are NaN with none)."""
    v = pd.to_numeric(x, errors="coerce").dropna().astype(float)
    if not len(v):
        return math.nan, math.nan
    half = 1.96 * v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else math.nan
    return float(v.mean()), float(half)
