"""Locating SUMO's binaries: the ``eclipse-sumo`` wheel, or ``SUMO_HOME``."""

from __future__ import annotations

import os
import shutil
from functools import cache
from pathlib import Path

from .errors import NetworkError


@cache
def sumo_binary(name: str) -> Path:
    """Path of a SUMO executable (``netconvert``, ``sumo``, ``sumo-gui``).

    Looked for in ``$SUMO_HOME/bin`` when SUMO_HOME is set, then in the installed
    ``eclipse-sumo`` package, then on PATH.
    """
    tried: list[str] = []
    home = os.environ.get("SUMO_HOME")
    candidates: list[Path] = []
    if home:
        candidates.append(Path(home) / "bin" / name)
    try:
        import sumo  # the eclipse-sumo wheel

        candidates.append(Path(sumo.__file__).parent / "bin" / name)
    except ImportError:
        tried.append("the Python package 'eclipse-sumo' (not installed)")
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
        tried.append(str(c))
    found = shutil.which(name)
    if found:
        return Path(found)
    tried.append(f"'{name}' on PATH")
    raise NetworkError(
        f"SUMO executable '{name}' not found; looked for: {', '.join(tried)}. "
        "Install the 'eclipse-sumo' package or set SUMO_HOME to a SUMO installation."
    )


#: Prefix of a path relative to the installed SUMO's root (scenario files).
SUMO_PREFIX = "sumo:"


def sumo_roots() -> list[Path]:
    """Where SUMO's own files may be, in order: ``$SUMO_HOME`` when set, then the
    ``eclipse-sumo`` package directory (its ``tools/`` and ``data/``). Importing
    libsumo sets SUMO_HOME to the data-only ``sumo_data`` package when it was
    unset, which is why both are tried."""
    roots = []
    home = os.environ.get("SUMO_HOME")
    if home:
        roots.append(Path(home))
    try:
        import sumo  # the eclipse-sumo wheel

        roots.append(Path(sumo.__file__).parent)
    except ImportError:
        pass
    if not roots:
        raise NetworkError(
            "no SUMO installation: set SUMO_HOME or install the 'eclipse-sumo' package"
        )
    return roots


def resolve_sumo_path(text: str, base: Path) -> Path:
    """A path from a scenario file: ``sumo:<relative path>`` is relative to the
    installed SUMO (the first of :func:`sumo_roots` that has the file), so that
    SUMO's own examples need no copy; anything else is relative to ``base``
    unless absolute."""
    if text.startswith(SUMO_PREFIX):
        rel = text[len(SUMO_PREFIX) :].lstrip("/")
        roots = sumo_roots()
        return next((r / rel for r in roots if (r / rel).is_file()), roots[-1] / rel)
    p = Path(text)
    return p if p.is_absolute() else base / p
