"""Rebuild a copy of a network with one junction made unsignalized.

With ``-s net.net.xml`` input, ``--tls.unset`` was ignored by netconvert 1.28
(docs/design.md, "SUMO facts"); a node patch that sets the junction's type works and
drops its traffic light. The patch also restates every junction's original
shape, because rebuilding an old network with today's defaults (junction radius)
can move its lanes.
"""

from __future__ import annotations

import hashlib
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from .build import build_cached, check_junction_type, run_netconvert
from .errors import NetworkError


def unsignalize_net(
    net_path: str | os.PathLike,
    junction_id: str | Sequence[str],
    *,
    junction_type: str = "priority",
    out_dir: str | os.PathLike | None = None,
) -> Path:
    """A copy of ``net_path`` where junction ``junction_id`` (or each of a list
    of ids) has no traffic light and type ``junction_type``; cached by the
    source file's content. The source file is never modified."""
    check_junction_type(junction_type)
    wanted = {junction_id} if isinstance(junction_id, str) else set(junction_id)
    key = junction_id if isinstance(junction_id, str) else sorted(wanted)
    src = Path(net_path).resolve()
    digest = hashlib.sha256(src.read_bytes()).hexdigest()[:16]
    params = {"source_sha": digest, "junction": key, "junction_type": junction_type}

    def make(tmp: Path) -> Path:
        if src.suffix == ".gz":
            import gzip

            root = ET.fromstring(gzip.decompress(src.read_bytes()))
        else:
            root = ET.parse(src).getroot()
        nodes = ET.Element("nodes")
        found = set()
        for j in root.iter("junction"):
            if j.get("type") == "internal":
                continue
            attrs = {"id": j.get("id"), "x": j.get("x"), "y": j.get("y")}
            if j.get("shape"):
                attrs["shape"] = j.get("shape")
            if j.get("id") in wanted:
                attrs["type"] = junction_type
                found.add(j.get("id"))
            ET.SubElement(nodes, "node", attrs)
        if found != wanted:
            missing = ", ".join(sorted(wanted - found))
            raise NetworkError(f"{src}: no junction {missing} to unsignalize")
        patch = tmp / "unsignalize.nod.xml"
        ET.ElementTree(nodes).write(patch, encoding="utf-8", xml_declaration=True)
        out = tmp / "out.net.xml"
        run_netconvert(
            ["-s", str(src), "-n", patch.name, "-o", out.name, "--no-warnings", "true"], cwd=tmp
        )
        return out

    return build_cached(
        f"unsignalized-{src.name.split('.')[0]}", params, Path(out_dir) if out_dir else None, make
    )
