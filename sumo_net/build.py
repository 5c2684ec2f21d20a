"""Building unsignalized junction networks with SUMO's own netconvert.

Networks are generated as plain XML (nodes, edges) and converted by the
``netconvert`` of the installed ``eclipse-sumo`` wheel (or ``SUMO_HOME``). Built
networks are cached by their parameters: a second build with the same parameters
reads the cached file and runs no netconvert.

Conventions: the junction is node ``C`` at the origin (m). An arm's heading is a
compass bearing in degrees (0 = north, 90 = east, clockwise, as SUMO's vehicle
angle), pointing from the junction out along the arm. Arm ``X`` has the incoming
edge ``X2C`` and the outgoing edge ``C2X``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import shutil
import subprocess
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from .errors import NetworkError
from .sumo_home import sumo_binary

JUNCTION_TYPES = ("priority", "right_before_left", "allway_stop", "unregulated")
#: Arms closer than this (deg) would overlap near the junction.
MIN_ARM_SEPARATION_DEG = 20.0
#: Speed limit of the generated lanes (m/s): above the paper's 10 m/s.
DEFAULT_SPEED = 13.89
#: Width (m) of the sidewalks and zebra crossings a built junction gets with
#: ``crossings=True``. netconvert lays a crossing inside the box against its
#: border, which is a sidewalk's width beyond the crossing road's lanes: a
#: crossing wider than the sidewalk reaches over those lanes (netconvert's
#: default 4 m over 2 m sidewalks put people in the through cars' way, where
#: SUMO sees no conflict), so both are 3 m.
SIDEWALK_WIDTH = 3.0
CROSSING_WIDTH = 3.0
#: A junction with crossings keeps netconvert's corner radius (m), corner
#: detail and turning-speed limits: with a sharp box (radius 0, corner detail 0)
#: a turning car's body sweeps over the corners' walking areas where people
#: wait, and a turn at full speed past a zebra is not what a street has.
CROSSINGS_RADIUS = 4.0


def _options(crossings: bool) -> tuple[str, ...]:
    """netconvert's options for a built junction (with crossings: its own
    corner shape and turning-speed limits, see :data:`CROSSINGS_RADIUS`)."""
    if not crossings:
        return _NETCONVERT_OPTIONS
    drop = {"--junctions.corner-detail", "--junctions.limit-turn-speed"}
    pairs = zip(_NETCONVERT_OPTIONS[::2], _NETCONVERT_OPTIONS[1::2], strict=True)
    return tuple(x for k, v in pairs if k not in drop for x in (k, v))
log = logging.getLogger(__name__)
_BUILDER_VERSION = 1

_NETCONVERT_OPTIONS = (
    "--no-turnarounds",
    "true",
    "--offset.disable-normalization",
    "true",
    "--junctions.corner-detail",
    "0",
    # without this, right turns get a 4.14 m/s limit (docs/design.md, "SUMO facts")
    "--junctions.limit-turn-speed",
    "-1",
    "--precision",
    "4",
    "--no-warnings",
    "true",
)


@dataclass(frozen=True)
class Arm:
    """One arm of a junction.

    heading_deg: compass bearing from the junction out along the arm (deg);
    length_m: length of the approach lane (m); lanes_in / lanes_out: lanes towards
    and away from the junction; name: used in node and edge ids.
    """

    heading_deg: float
    length_m: float
    lanes_in: int = 1
    lanes_out: int = 1
    name: str | None = None
    speed: float = DEFAULT_SPEED


def default_cache_dir() -> Path:
    """The user cache for built networks (``$BRAID_JUNCTIONS_CACHE``, else
    ``$XDG_CACHE_HOME/braid-junctions``, else ``~/.cache/braid-junctions``)."""
    env = os.environ.get("BRAID_JUNCTIONS_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "braid-junctions"


def _as_arms(arms: Sequence[object]) -> list[Arm]:
    out: list[Arm] = []
    for k, a in enumerate(arms):
        if isinstance(a, Arm):
            arm = a
        else:
            try:
                heading, length = a  # type: ignore[misc]
                arm = Arm(float(heading), float(length))
            except (TypeError, ValueError) as exc:
                raise NetworkError(
                    f"arm {k}: {a!r} is not an Arm or a (heading_deg, length_m) pair"
                ) from exc
        out.append(arm)
    return out


def check_junction_type(junction_type: str) -> str:
    """``junction_type`` if SUMO makes vehicles yield there (or unregulated)."""
    if junction_type not in JUNCTION_TYPES:
        allowed = ", ".join(JUNCTION_TYPES)
        raise NetworkError(f"junction_type {junction_type!r} is not supported; allowed: {allowed}")
    return junction_type


def _validate(arms: list[Arm], lane_width: float, junction_type: str) -> list[Arm]:
    check_junction_type(junction_type)
    if not (isinstance(lane_width, int | float) and math.isfinite(lane_width) and lane_width > 0):
        raise NetworkError(f"lane_width must be a positive number of metres, got {lane_width!r}")
    if len(arms) < 3:
        raise NetworkError(f"a junction needs at least 3 arms, got {len(arms)}")
    names = []
    for k, a in enumerate(arms):
        if not (math.isfinite(a.length_m) and a.length_m > 0):
            raise NetworkError(f"arm {k}: length_m must be > 0 (m), got {a.length_m!r}")
        if not math.isfinite(a.heading_deg):
            raise NetworkError(
                f"arm {k}: heading_deg must be a finite number, got {a.heading_deg!r}"
            )
        for attr in ("lanes_in", "lanes_out"):
            v = getattr(a, attr)
            if not isinstance(v, int) or v < 1 or v > 8:
                raise NetworkError(f"arm {k}: {attr} must be an integer in 1..8, got {v!r}")
        if not (math.isfinite(a.speed) and a.speed > 0):
            raise NetworkError(f"arm {k}: speed must be > 0 (m/s), got {a.speed!r}")
        names.append(a.name or f"A{k}")
    if len(set(names)) != len(names) or "C" in names:
        raise NetworkError(f"arm names must be unique and not 'C', got {names}")
    order = sorted(range(len(arms)), key=lambda k: arms[k].heading_deg % 360.0)
    for i, k in enumerate(order):
        nxt = order[(i + 1) % len(order)]
        gap = (arms[nxt].heading_deg - arms[k].heading_deg) % 360.0
        if gap < MIN_ARM_SEPARATION_DEG:
            raise NetworkError(
                f"arms {k} ({arms[k].heading_deg} deg) and {nxt} ({arms[nxt].heading_deg} deg) "
                f"overlap: headings must be at least {MIN_ARM_SEPARATION_DEG} deg apart"
            )
    return [
        Arm(a.heading_deg, a.length_m, a.lanes_in, a.lanes_out, names[k], a.speed)
        for k, a in enumerate(arms)
    ]


def _write_plain(
    folder: Path,
    arms: list[Arm],
    dists: list[float],
    lane_width: float,
    junction_type: str,
    crossings: bool = False,
) -> tuple[Path, ...]:
    """The plain nodes and edges (and, with ``crossings``, sidewalks on every
    edge and a connection file with a zebra across every arm) of a junction."""
    nodes = ET.Element("nodes")
    radius = f"{CROSSINGS_RADIUS}" if crossings else "0"
    ET.SubElement(nodes, "node", id="C", x="0", y="0", type=junction_type, radius=radius)
    edges = ET.Element("edges")
    for a, d in zip(arms, dists, strict=True):
        th = math.radians(a.heading_deg)
        x, y = d * math.sin(th), d * math.cos(th)
        ET.SubElement(nodes, "node", id=a.name, x=f"{x:.6f}", y=f"{y:.6f}", type="dead_end")
        common = {"speed": f"{a.speed}", "width": f"{lane_width}", "spreadType": "right"}
        if crossings:
            common["sidewalkWidth"] = f"{SIDEWALK_WIDTH}"
        ET.SubElement(
            edges,
            "edge",
            id=f"{a.name}2C",
            attrib={"from": a.name, "to": "C", "numLanes": str(a.lanes_in), **common},
        )
        ET.SubElement(
            edges,
            "edge",
            id=f"C2{a.name}",
            attrib={"from": "C", "to": a.name, "numLanes": str(a.lanes_out), **common},
        )
    nod, edg = folder / "junction.nod.xml", folder / "junction.edg.xml"
    ET.ElementTree(nodes).write(nod, encoding="utf-8", xml_declaration=True)
    ET.ElementTree(edges).write(edg, encoding="utf-8", xml_declaration=True)
    if not crossings:
        return nod, edg
    # priority="true": a zebra, where vehicles yield to people on or stepping onto it
    con = ET.Element("connections")
    for a in arms:
        ET.SubElement(
            con,
            "crossing",
            node="C",
            edges=f"{a.name}2C C2{a.name}",
            priority="true",
            width=f"{CROSSING_WIDTH}",
        )
    path = folder / "junction.con.xml"
    ET.ElementTree(con).write(path, encoding="utf-8", xml_declaration=True)
    return nod, edg, path


def run_netconvert(args: Sequence[str], cwd: Path) -> None:
    """Run netconvert with ``args``; a failure raises NetworkError with its output."""
    exe = sumo_binary("netconvert")
    proc = subprocess.run([str(exe), *args], cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-8:]
        # a crash prints nothing: say how it ended (eclipse-sumo 1.28 segfaults on its own
        # tools/game/bs3d network given a node patch)
        how = f"exit code {proc.returncode}"
        if proc.returncode < 0:
            how = f"killed by signal {-proc.returncode}"
        raise NetworkError(
            f"netconvert failed ({how}; arguments: {' '.join(args)}):\n  " + "\n  ".join(tail)
        )


def _approach_lengths(net_path: Path, arms: list[Arm]) -> list[float]:
    """Length (m) of the shortest incoming lane of every arm in a built net."""
    root = ET.parse(net_path).getroot()
    lengths = {}
    for edge in root.iter("edge"):
        eid = edge.get("id", "")
        if eid.endswith("2C") and edge.get("function") is None:
            lengths[eid[:-2]] = min(
                float(ln.get("length"))
                for ln in edge.iter("lane")
                if ln.get("allow") != "pedestrian"  # a sidewalk ends elsewhere
            )
    return [lengths[a.name] for a in arms]


def _cache_key(kind: str, params: dict) -> str:
    blob = json.dumps({"kind": kind, "v": _BUILDER_VERSION, **params}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def build_cached(kind: str, params: dict, out_dir: Path | None, make) -> Path:
    """Return ``<root>/<kind>-<key>/<kind>.net.xml``, building it with ``make(tmp)``
    in a temporary folder renamed into place only when complete. A cached net
    whose bytes no longer match the checksum written beside it (a disk error, a
    hand edit, a cache from before checksums) is built again, with a warning."""
    root = Path(out_dir) if out_dir is not None else default_cache_dir() / "nets"
    target = root / f"{kind}-{_cache_key(kind, params)}"
    net = target / "net.net.xml"
    if net.is_file():
        if _intact(target, net):
            return net
        log.warning("cached network %s is damaged: building it again", net)
        shutil.rmtree(target, ignore_errors=True)
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{kind}-", dir=root))
    try:
        built = make(tmp)
        built.rename(tmp / net.name)
        (tmp / "params.json").write_text(json.dumps(params, indent=1, sort_keys=True))
        (tmp / _CHECKSUM).write_text(_sha256(tmp / net.name))
        try:
            tmp.rename(target)
        except OSError:
            if not net.is_file():  # lost a race to a broken folder: replace it
                shutil.rmtree(target, ignore_errors=True)
                tmp.rename(target)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return net


#: the file beside a cached net holding its sha256 (hex)
_CHECKSUM = "net.sha256"


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _intact(target: Path, net: Path) -> bool:
    """Whether a cached net's bytes match the checksum written when it was built
    (a net cached before checksums existed gets one if it parses whole)."""
    check = target / _CHECKSUM
    try:
        if check.is_file():
            return check.read_text().strip() == _sha256(net)
        ET.parse(net)
        check.write_text(_sha256(net))
        return True
    except (OSError, ET.ParseError):
        return False


def build_junction(
    arms: Sequence[object],
    out_dir: str | os.PathLike | None = None,
    *,
    lane_width: float = 3.6,
    junction_type: str = "priority",
    crossings: bool = False,
) -> Path:
    """Build a junction with k >= 3 arms at arbitrary headings; returns the ``.net.xml``.

    ``arms``: ``(heading_deg, length_m)`` pairs or :class:`Arm` objects. The
    junction box is as wide as the roads (junction radius 0). Each arm's dead end
    is placed so that its approach lanes are ``length_m`` long (two netconvert
    runs: the second corrects the distances measured on the first).
    ``crossings``: a sidewalk on every edge and a zebra crossing (pedestrians
    have priority) across every arm at the junction, with SUMO's walking areas
    at the corners (both :data:`SIDEWALK_WIDTH` wide), the box's corners
    rounded and turns limited to netconvert's turning speeds
    (:data:`CROSSINGS_RADIUS`).
    """
    arm_list = _validate(_as_arms(arms), lane_width, junction_type)
    params = {
        "arms": [asdict(a) for a in arm_list],
        "lane_width": lane_width,
        "junction_type": junction_type,
    }
    if crossings:  # only then: the nets built before crossings keep their cache key
        params["crossings"] = [SIDEWALK_WIDTH, CROSSING_WIDTH, CROSSINGS_RADIUS]

    def make(tmp: Path) -> Path:
        # first guess: the box reaches about half the crossing road's width
        half = max((a.lanes_in + a.lanes_out) for a in arm_list) * lane_width / 2.0
        dists = [a.length_m + half for a in arm_list]
        out = tmp / "out.net.xml"
        for _ in range(3):
            files = _write_plain(tmp, arm_list, dists, lane_width, junction_type, crossings)
            run_netconvert(
                [
                    "-n",
                    files[0].name,
                    "-e",
                    files[1].name,
                    *(["-x", files[2].name] if crossings else []),
                    "-o",
                    out.name,
                    *_options(crossings),
                ],
                cwd=tmp,
            )
            got = _approach_lengths(out, arm_list)
            err = [a.length_m - g for a, g in zip(arm_list, got, strict=True)]
            if max(abs(e) for e in err) < 5e-4:
                break
            dists = [d + e for d, e in zip(dists, err, strict=True)]
        else:
            raise NetworkError(f"could not place the arms to get approach lengths {params}")
        return out

    return build_cached("junction", params, Path(out_dir) if out_dir else None, make)


def build_four_way(
    out_dir: str | os.PathLike | None = None,
    *,
    approach_length: float = 50.0,
    lane_width: float = 3.6,
    junction_type: str = "priority",
    lanes: int = 1,
    crossings: bool = False,
) -> Path:
    """The paper's symmetric 4-way junction: arms N, E, S, W, ``lanes`` lanes each
    way (the paper: one), approach lanes ``approach_length`` (m), lanes
    ``lane_width`` (m), a 7.2 m x 7.2 m box at the origin (for one 3.6 m lane each
    way), no U-turns, no turn-speed limits. With one lane each way the net is the
    one built before ``lanes`` existed (same cache key). ``crossings``: sidewalks
    and a zebra across every arm (:func:`build_junction`; the box then holds
    the crossings and rounded corners)."""
    arms = [
        Arm(h, approach_length, lanes, lanes, name=nm)
        for h, nm in ((0, "N"), (90, "E"), (180, "S"), (270, "W"))
    ]
    if not (isinstance(approach_length, int | float) and approach_length > 0):
        raise NetworkError(f"approach_length must be > 0 (m), got {approach_length!r}")
    return build_junction(
        arms, out_dir, lane_width=lane_width, junction_type=junction_type, crossings=crossings
    )


def build_grid(
    out_dir: str | os.PathLike | None = None,
    *,
    rows: int = 3,
    columns: int = 3,
    spacing: float = 150.0,
    approach_length: float = 50.0,
    lanes: int = 1,
    lane_width: float = 3.6,
    junction_type: str = "priority",
    crossings: bool = False,
) -> Path:
    """A grid of ``rows`` x ``columns`` junctions ``spacing`` m apart, each
    fringe junction with a road of ``approach_length`` m to a dead end, ``lanes``
    lanes each way, through SUMO's ``netgenerate --grid``. Junction ids are
    netgenerate's: column letter and row number (``A0``, ``B0``, ..., ``A1``);
    the fringe dead ends are ``left0``, ``bottom1``, ``right0``, ``top2``, ...
    One row of two columns is a corridor of two junctions. ``crossings``:
    sidewalks on every road and a zebra across every arm of every junction
    (as :func:`build_junction`'s, :data:`SIDEWALK_WIDTH` and
    :data:`CROSSING_WIDTH` wide, corners of :data:`CROSSINGS_RADIUS`)."""
    for name, value, lo in (("rows", rows, 1), ("columns", columns, 1), ("lanes", lanes, 1)):
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= lo):
            raise NetworkError(f"grid {name} must be an integer >= {lo}, got {value!r}")
    if rows * columns < 2:
        raise NetworkError("a grid needs at least 2 junctions (rows x columns >= 2)")
    if rows * columns > 400:
        raise NetworkError(f"a grid of {rows} x {columns} junctions is over the 400 allowed")
    for name, value in (("spacing", spacing), ("approach_length", approach_length)):
        if not (isinstance(value, int | float) and 10.0 <= value <= 10_000.0):
            raise NetworkError(f"grid {name} must be in [10, 10000] m, got {value!r}")
    check_junction_type(junction_type)
    params = {
        "rows": rows,
        "columns": columns,
        "spacing": float(spacing),
        "approach_length": float(approach_length),
        "lanes": lanes,
        "lane_width": float(lane_width),
        "junction_type": junction_type,
    }
    if crossings:  # only then: the grids built before crossings keep their cache key
        params["crossings"] = [SIDEWALK_WIDTH, CROSSING_WIDTH, CROSSINGS_RADIUS]

    def make(tmp: Path) -> Path:
        out = tmp / "out.net.xml"
        exe = sumo_binary("netgenerate")
        proc = subprocess.run(
            [str(exe), *_grid_args(params), "-o", out.name],
            cwd=tmp,
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-10:]
            raise NetworkError("netgenerate failed:\n  " + "\n  ".join(tail))
        return _zebras(tmp, out) if crossings else out

    return build_cached("grid", params, Path(out_dir) if out_dir else None, make)


def _zebras(tmp: Path, net: Path) -> Path:
    """``net`` with every crossing a zebra: netgenerate guesses crossings
    without priority and has no option for it, so the net goes through
    netconvert's plain files, its crossings get ``priority="1"`` and it is
    built again (crossings at the grid's dead ends, which no car passes
    through a junction to meet, are dropped)."""
    run_netconvert(["-s", net.name, "--plain-output-prefix", "plain", "--no-warnings", "true"], tmp)
    con_path = tmp / "plain.con.xml"
    tree = ET.parse(con_path)
    dead = {n.get("id") for n in ET.parse(tmp / "plain.nod.xml").getroot().iter("node")
            if n.get("type") == "dead_end"}
    root = tree.getroot()
    for c in list(root.iter("crossing")):
        if c.get("node") in dead:
            root.remove(c)
            continue
        c.set("priority", "1")
        c.attrib.pop("outlineShape", None)  # netconvert lays it out again
    tree.write(con_path, encoding="utf-8", xml_declaration=True)
    out = tmp / "zebras.net.xml"
    run_netconvert(
        [
            "-n", "plain.nod.xml", "-e", "plain.edg.xml", "-x", con_path.name,
            *_options(True), "-o", out.name,
        ],
        tmp,
    )
    return out


def _grid_args(p: dict) -> list[str]:
    """netgenerate's options for a grid of :func:`build_grid`'s parameters."""
    walks: list[str] = []
    if "crossings" in p:  # sidewalks and crossings on every road (the roads' speed is 13.89)
        sidewalk, crossing, radius = p["crossings"]
        walks = [
            "--sidewalks.guess", "--sidewalks.guess.max-speed", "100",
            "--crossings.guess", "--crossings.guess.speed-threshold", "100",
            "--default.sidewalk-width", repr(sidewalk),
            "--default.crossing-width", repr(crossing),
            "--default.junctions.radius", repr(radius),
        ]
    return [
        "--grid",
        "--grid.x-number",
        str(p["columns"]),
        "--grid.y-number",
        str(p["rows"]),
        "--grid.length",
        repr(p["spacing"]),
        "--grid.attach-length",
        repr(p["approach_length"]),
        "--default.lanenumber",
        str(p["lanes"]),
        "--default.lanewidth",
        repr(p["lane_width"]),
        "--default.speed",
        repr(DEFAULT_SPEED),
        "--default-junction-type",
        p["junction_type"],
        # the options netconvert gets for our single junctions
        *_options("crossings" in p),
        *walks,
    ]
