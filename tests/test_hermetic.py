"""The suite and the tool keep to their own temporary folders: every test has a
private ``TMPDIR`` (conftest), the guard fails a test that leaves files there or
in the shared folder, and a run or a sweep removes its temporary files on every
exit it can see (normal, error, SIGINT, SIGTERM to the process or its group)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from sumo_net.study import cli

ROOT = Path(__file__).resolve().parents[1]

FLOWS = """
name = "flows"
[network]
kind = "four_way"
[[flows]]
id = "S"
from = "S2C"
turns = { straight = 0.6, left = 0.2, right = 0.2 }
rate = 600.0
[[flows]]
id = "E"
from = "E2C"
turns = { straight = 0.6, left = 0.2, right = 0.2 }
rate = 600.0
[controller]
condition = "C1"
[run]
seed = 3
duration = DURATION
SWEEP
"""


def _scenario(tmp_path: Path, duration: float, sweep: str = "") -> Path:
    p = tmp_path / "sc.toml"
    p.write_text(FLOWS.replace("DURATION", str(duration)).replace("SWEEP", sweep))
    return p


def test_each_test_has_a_private_tmpdir(private_tmpdir):
    from conftest import SHARED_TMP

    assert os.environ["TMPDIR"] == str(private_tmpdir)
    assert Path(tempfile.gettempdir()) == private_tmpdir != SHARED_TMP
    assert not list(private_tmpdir.iterdir())


@pytest.mark.slow
def test_the_guard_fails_a_test_that_leaves_temporary_files(pytester):
    """The guard itself can fail: a leak into the test's TMPDIR, and a ``bj-*``
    entry written past TMPDIR into the folder that was shared at start."""
    pytester.makeconftest((ROOT / "tests" / "conftest.py").read_text())
    pytester.makeini("[pytest]\nmarkers =\n    leaves_tmp: may leave these names\n")
    pytester.makepyfile(
        test_leaks="""
import tempfile
from pathlib import Path
import conftest
import pytest

def test_leaks_into_tmpdir():
    Path(tempfile.gettempdir(), "bj-run-leak").mkdir()

def test_writes_to_the_shared_folder():
    Path(conftest.SHARED_TMP, "bj-shared-leak").mkdir()

@pytest.mark.leaves_tmp("allowed")
def test_leaves_only_what_it_may():
    Path(tempfile.gettempdir(), "allowed").mkdir()

def test_clean():
    pass
"""
    )
    try:
        result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
        result.assert_outcomes(passed=4, errors=2)
        text = result.stdout.str()
        assert "the test left temporary files in its TMPDIR: ['bj-run-leak']" in text
        assert "the suite wrote to the shared temporary folder" in text
        assert "['bj-shared-leak']" in text
    finally:
        # the inner session's shared folder is this test's TMPDIR
        (Path(tempfile.gettempdir()) / "bj-shared-leak").rmdir()


def test_a_failed_run_leaves_no_temporary_file(tmp_path, private_tmpdir):
    """``--out`` names a file: the run fails, and the trajectory table it kept
    for the caller is removed with its work folder."""
    blocker = tmp_path / "out"
    blocker.write_text("a file, not a folder")
    assert cli.main(["run", str(_scenario(tmp_path, 20.0)), "--out", str(blocker)]) != 0
    assert not list(private_tmpdir.iterdir())


@pytest.fixture
def start():
    """Start the tool in a process group of its own (as a shell job or a CI step
    does); whatever is still running when the test ends is killed."""
    started: list[subprocess.Popen] = []

    def _start(args: list[str]) -> subprocess.Popen:
        proc = subprocess.Popen(
            [sys.executable, "-m", "sumo_net.study.cli", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
            # a job started with '&' by a non-interactive shell (a CI step) has
            # SIGINT ignored, and Python then installs no KeyboardInterrupt: the
            # tool is tested with the disposition a terminal gives it
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )
        started.append(proc)
        return proc

    yield _start
    for proc in started:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.communicate()


def _stepping(tmpdir: Path) -> int:
    """How many runs in ``tmpdir`` are past SUMO's start, in the step loop (their
    streamed trajectory table has rows): a signal sent while SUMO loads could be
    taken by SUMO rather than by Python (a run went on for minutes once, under
    load, when the signal came 1 s after the route file was written)."""
    return sum(f.stat().st_size > 0 for f in tmpdir.glob("bj-run-*/trajectories.*"))


def _group_gone(pgid: int) -> bool:
    """Whether no process of group ``pgid`` is left (a sweep and its workers)."""
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return True
    return False


def _wait_for(predicate, timeout: float = 60.0) -> None:
    t0 = time.monotonic()
    while not predicate():
        assert time.monotonic() - t0 < timeout, "timed out waiting"
        time.sleep(0.2)


@pytest.mark.slow
def test_sigint_removes_the_run_folder(tmp_path, private_tmpdir, start):
    proc = start(["run", str(_scenario(tmp_path, 30000.0)), "--out", str(tmp_path / "o")])
    _wait_for(lambda: _stepping(private_tmpdir) == 1)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert not list(private_tmpdir.iterdir())


@pytest.mark.slow
def test_sigterm_to_a_sweeps_group_removes_every_workers_folder(tmp_path, private_tmpdir, start):
    """A timeout or ``kill -- -PGID`` sends SIGTERM to the sweep and its workers:
    each worker closes SUMO and removes its folder before it exits."""
    sweep = '[sweep]\n"flows.*.rate" = [300.0, 600.0, 900.0]'
    p = _scenario(tmp_path, 30000.0, sweep)
    out = tmp_path / "s"
    proc = start(["sweep", str(p), "--conditions", "C1", "--jobs", "2", "--out", str(out)])
    # both workers are inside a run
    _wait_for(lambda: _stepping(private_tmpdir) == 2)
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err

    _wait_for(lambda: _group_gone(proc.pid), timeout=30)  # no worker, hence no SUMO, is left
    assert not list(private_tmpdir.iterdir())


@pytest.mark.slow
def test_sigkill_to_a_sweep_stops_its_workers(tmp_path, private_tmpdir, start):
    """A sweep killed with SIGKILL (``kill -9``, the OOM killer) cannot stop its
    workers: each notices that its parent is gone, closes SUMO, removes its
    folder and exits (before: they ran on for minutes, storing nothing)."""
    sweep = '[sweep]\n"flows.*.rate" = [300.0, 600.0, 900.0]'
    p = _scenario(tmp_path, 30000.0, sweep)
    out = str(tmp_path / "s")
    proc = start(["sweep", str(p), "--conditions", "C1", "--jobs", "2", "--out", out])
    _wait_for(lambda: _stepping(private_tmpdir) == 2)
    proc.send_signal(signal.SIGKILL)  # the parent alone, not its group
    proc.communicate(timeout=60)

    _wait_for(lambda: _group_gone(proc.pid), timeout=30)
    # a worker's folder is removed on its way out; the parent's own entries
    # (a SIGKILLed process removes nothing) are none: it ran no simulation
    assert not list(private_tmpdir.glob("bj-run-*"))
