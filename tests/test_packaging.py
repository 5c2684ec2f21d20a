"""The project stands alone: ``braid-junctions paper`` runs from a wheel
installed into a fresh virtual environment, far from the checkout."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_paper_runs_from_an_installed_wheel(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--quiet",
            "-w",
            str(wheels),
            str(ROOT),
        ],
        check=True,
    )
    (wheel,) = wheels.glob("braid_junctions-*.whl")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=False)
    py = env_dir / "bin" / "python"
    site = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    # The dependencies (SUMO, numpy, ...) come from this test's environment,
    # appended after the fresh site-packages; the project itself only from the wheel.
    Path(site, "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(py),
            "install",
            "--no-deps",
            "--quiet",
            str(wheel),
        ],
        check=True,
    )
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {**os.environ, "PYTHONPATH": ""}
    where = subprocess.run(
        [str(py), "-c", "import sumo_net; print(sumo_net.__file__)"],
        cwd=work,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    # the wheel, not the checkout (paths compared as paths: a checkout at /x/ci
    # is no prefix of a temporary folder at /x/citmp)
    installed = Path(where).resolve()
    assert installed.is_relative_to(env_dir.resolve()), where
    assert not installed.is_relative_to(ROOT.resolve()), where
    out = work / "paper"
    proc = subprocess.run(
        [
            str(env_dir / "bin" / "braid-junctions"),
            "paper",
            "--quick",
            "--limit",
            "1",
            "--no-baselines",
            "--jobs",
            "1",
            "--quiet",
            "--out",
            str(out),
        ],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    rows = pd.read_csv(out / "results.csv")
    assert len(rows) == 6 * 5  # six paper scenarios x C1-C5, one experiment each
    assert rows.error.isna().all()
    assert (out / "claims.md").is_file()
