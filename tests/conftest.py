"""Shared fixtures: a hermetic environment (private temporary folder, network
cache and tool caches), the paper's net, SUMO's own cross.

Hermetic: every test runs with ``TMPDIR`` (and :data:`tempfile.tempdir`) pointed
at a folder of its own, so that the tool and every process a test starts write
their temporary files there, and a leftover of any other process in the
machine's shared temporary folder cannot change a result. After each test its
folder must be empty (a run cleans up on every exit it can see); at the end of
the session the shared folder must hold no new ``bj-*`` entry (nothing bypasses
``TMPDIR``; checked once per session, not per test, so that a run of the tool
that someone starts beside the suite trips it as rarely as possible).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

pytest_plugins = ["pytester"]  # test_hermetic runs the guard on an inner session

#: the machine's shared temporary folder, read before any test changes TMPDIR
SHARED_TMP = Path(tempfile.gettempdir())
#: the prefix of every temporary file or folder the tool makes
OUR_PREFIX = "bj-"


def _set_env(name: str, value: str | None) -> None:
    if value is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = value


@pytest.fixture(scope="session", autouse=True)
def _isolated_net_cache(tmp_path_factory):
    """Built networks go to a per-session cache, not the user's; so do the
    caches of matplotlib and of anything that follows XDG (pip in the packaging
    test)."""
    root = tmp_path_factory.mktemp("session")
    private = {
        "BRAID_JUNCTIONS_CACHE": root / "net-cache",
        "MPLCONFIGDIR": root / "mpl",
        "XDG_CACHE_HOME": root / "xdg-cache",
        "NUMBA_CACHE_DIR": root / "numba-cache",
    }
    old = {name: os.environ.get(name) for name in private}
    for name, path in private.items():
        path.mkdir()
        os.environ[name] = str(path)
    yield
    for name, value in old.items():
        _set_env(name, value)


def _ours(folder: Path) -> set[str]:
    return {p.name for p in folder.glob(f"{OUR_PREFIX}*")}


@pytest.fixture(scope="session", autouse=True)
def _shared_tmp_untouched():
    """No test writes the tool's files into the shared temporary folder."""
    before = _ours(SHARED_TMP)
    yield
    new = sorted(_ours(SHARED_TMP) - before)
    assert not new, (
        f"the suite wrote to the shared temporary folder {SHARED_TMP}: {new} "
        "(or a run of the tool outside the suite did, at the same time)"
    )


@pytest.fixture(autouse=True)
def private_tmpdir(tmp_path_factory, request) -> Path:
    """This test's own temporary folder, as ``TMPDIR`` for the tool and for
    every process the test starts. A test that leaves files there on purpose
    marks itself ``leaves_tmp(name, ...)`` with the names it may leave."""
    folder = tmp_path_factory.mktemp("tmpdir")
    old_env, old_tempdir = os.environ.get("TMPDIR"), tempfile.tempdir
    os.environ["TMPDIR"] = str(folder)
    tempfile.tempdir = str(folder)
    try:
        yield folder
    finally:
        _set_env("TMPDIR", old_env)
        tempfile.tempdir = old_tempdir
    marker = request.node.get_closest_marker("leaves_tmp")
    allowed = set(marker.args) if marker is not None else set()
    left = sorted(p.name for p in folder.iterdir() if p.name not in allowed)
    assert not left, f"the test left temporary files in its TMPDIR: {left}"


@pytest.fixture(scope="session")
def paper_net(_isolated_net_cache) -> Path:
    from sumo_net import build_four_way

    return build_four_way()


@pytest.fixture(scope="session")
def paper_junction(paper_net):
    from sumo_net import load_junction

    return load_junction(paper_net)


@pytest.fixture(scope="session")
def sumo_cross_net() -> Path:
    """A real network no one here wrote: SUMO's own game/cross example."""
    import sumo

    path = Path(sumo.__file__).parent / "tools" / "game" / "cross" / "cross.net.xml"
    if not path.is_file():
        pytest.skip("eclipse-sumo does not ship tools/game/cross/cross.net.xml")
    return path
