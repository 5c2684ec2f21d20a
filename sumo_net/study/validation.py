"""Validation helpers that name the file and the key of a scenario problem."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..errors import NetworkError
from ..sumo_home import SUMO_PREFIX, resolve_sumo_path
from .scenario_types import ScenarioError


class Validator:
    """Validation helpers that name the file and the key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.path}: {key}: {msg}", key, msg)

    def table(self, data: Any, key: str, allowed: set[str] | None) -> dict:
        if not isinstance(data, dict):
            raise self.fail(key, f"must be a table, got {type(data).__name__}")
        unknown = sorted(set(data) - allowed) if allowed is not None else []
        if unknown:
            raise self.fail(
                f"{key}.{unknown[0]}" if key else unknown[0],
                f"unknown key; allowed: {', '.join(sorted(allowed or ()))}",
            )
        return data

    def number(
        self,
        data: dict,
        key: str,
        full: str,
        default: float | None,
        lo: float = -math.inf,
        hi: float = math.inf,
        *,
        lo_open: bool = False,
    ) -> float:
        v = data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.fail(full, f"must be a number, got {v!r}")
        if v < lo or v > hi or (lo_open and v == lo):
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise self.fail(full, f"{v!r} is out of range; allowed: {rng}")
        return float(v)

    def optional_number(self, data: dict, key: str, full: str, **kw: Any) -> float | None:
        return None if key not in data else self.number(data, key, full, None, **kw)

    def integer(
        self, data: dict, key: str, full: str, default: int, lo: int = 0, hi: int | None = None
    ) -> int:
        v = data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None and v > hi):
            allowed = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
            raise self.fail(full, f"must be an integer {allowed}, got {v!r}")
        return v

    def boolean(self, data: dict, key: str, full: str, default: bool) -> bool:
        v = data.get(key, default)
        if not isinstance(v, bool):
            raise self.fail(full, f"must be true or false, got {v!r}")
        return v

    def string(
        self,
        data: dict,
        key: str,
        full: str,
        default: str | None = None,
        choices: tuple[str, ...] | None = None,
    ) -> str:
        v = data.get(key, default)
        if not isinstance(v, str) or (default is None and key not in data):
            raise self.fail(full, f"must be a string, got {v!r}")
        if choices and v not in choices:
            raise self.fail(full, f"{v!r} is not allowed; allowed: {', '.join(choices)}")
        return v

    def strings(self, data: dict, key: str, full: str) -> tuple[str, ...]:
        v = data.get(key, [])
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, list) or not all(isinstance(x, str) and x for x in v):
            raise self.fail(full, f"must be a list of strings, got {v!r}")
        return tuple(v)

    def file(self, text: str, full: str) -> str:
        """A file named in the scenario: relative to it, or ``sumo:...``."""
        try:
            p = resolve_sumo_path(text, self.path.parent)
        except NetworkError as exc:
            raise self.fail(full, str(exc)) from exc
        if not p.is_file():
            where = " (relative to the installed SUMO)" if text.startswith(SUMO_PREFIX) else ""
            raise self.fail(full, f"file {p} not found{where}")
        return str(p)
