"""What a run folder needs to travel: ``run.json`` names everything that produced
it (absolute paths, the scenario's content hash, condition, its version and
parameters, seed, the package's and SUMO's versions, the command), so that a
folder copied elsewhere can be read, animated and traced to its inputs."""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from . import conditions
from .fingerprint import inputs_hash
from .scenario import Experiment

#: the fields of a run's row that say what ran
_RAN = ("scenario", "condition", "condition_version", "index", "seed")


def package_version(name: str) -> str:
    """The installed version of distribution ``name`` ("unknown" when it is not
    installed, e.g. a checkout on ``PYTHONPATH``)."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "unknown"


def ignored_params(exp: Experiment, condition: str) -> dict[str, Any]:
    """The scenario's ``controller.params`` a condition does not read: all of
    them under SUMO's own models (which drive every car), none otherwise."""
    return dict(exp.params) if conditions.kind_of(condition) == "sumo" else {}


def run_info(
    exp: Experiment, condition: str, row: dict, net_path: Path, junctions: list[str]
) -> dict[str, Any]:
    """The content of ``run.json`` for experiment ``exp`` run under ``condition``
    (``row``: its row; ``net_path``: the network SUMO ran; ``junctions``: the
    controlled junctions' ids)."""
    source = Path(exp.scenario.source).resolve()
    ignored = ignored_params(exp, condition)
    return {
        "net": str(Path(net_path).resolve()),
        "junctions": junctions,
        **{k: row[k] for k in _RAN if k in row},
        "scenario_file": str(source),
        "scenario_sha256": inputs_hash(str(source)),  # the file and every file it names
        "params": {} if ignored else dict(exp.params),
        "params_ignored": ignored,
        "sweep_values": dict(exp.values),
        "versions": {
            "braid-junctions": package_version("braid-junctions"),
            "sumo": package_version("eclipse-sumo"),
            "libsumo": package_version("libsumo"),
            "python": platform.python_version(),
        },
        "command": sys.argv,
        "cwd": os.getcwd(),
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def write_run_info(out: Path, info: dict[str, Any]) -> Path:
    """Write ``run.json`` into ``out`` (strict JSON; a sweep value that is not
    JSON, none so far, is written as its text)."""
    p = Path(out) / "run.json"
    p.write_text(json.dumps(info, indent=1, default=str, allow_nan=False))
    return p
