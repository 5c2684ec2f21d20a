"""A flow scenario under a braid condition and under SUMO's priority junction,
side by side in one sitting: wall time per simulated second, their ratio, peak
memory and decisions per simulated second.

Each run is its own process (``braid-junctions run``, so start-up and SUMO are
included, as a user sees them), timed from outside with the operating system's
accounting of its peak memory; the two conditions alternate, ``--repeats``
times, and the ratio is taken pair by pair so that it holds while the
machine's speed drifts.

Without ``--warmup`` the run starts from an empty junction, so a short window
times the junction filling up: ``--warmup 300 --duration 120`` times it in
steady state (at 600 veh/h per approach C11 took 0.105 s per simulated second
over the first 120 s, and 0.187 over 300 s of warm-up and a 120 s window in another
sitting; BENCHMARKS.md, "C12").

Run:  .venv/bin/python tools/bench_flow.py [SCENARIO] [--condition NAME]
      [--baseline NAME] [--duration 120] [--warmup 0] [--repeats 3]
      (defaults: the newest braid condition beyond the paper's, SUMO's priority junction)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

from sumo_net.study import conditions

ROOT = Path(__file__).resolve().parents[1]


def _scenario(src: Path, duration: float | None, warmup: float | None) -> Path:
    """A copy of ``src`` beside it (so that the paths it names still resolve)
    with the run's warm-up and window replaced, or ``src`` itself."""
    data = tomllib.loads(src.read_text())
    if duration is None and warmup is None:
        return src
    lines = src.read_text().splitlines()
    run = data.get("run", {})
    run = {**run, **({"duration": duration} if duration is not None else {})}
    run = {**run, **({"warmup": warmup} if warmup is not None else {})}
    run["repeats"] = 1
    body, skip = [], False
    for ln in lines:
        if ln.strip().startswith("["):
            skip = ln.strip() == "[run]"
        if not skip:
            body.append(ln)
    body += ["", "[run]", *(f"{k} = {json.dumps(v)}" for k, v in run.items())]
    path = src.with_name(f".bench_flow_{os.getpid()}_{src.name}")
    path.write_text("\n".join(body) + "\n")
    return path


def _one(scenario: Path, condition: str, out: Path) -> dict:
    """One ``run`` as a child process: wall s, peak RSS MB, the measures."""
    cmd = [sys.executable, "-m", "sumo_net.study.cli", "run", str(scenario)]
    cmd += ["--condition", condition, "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    err = out.with_suffix(".stderr")
    t0 = time.perf_counter()
    with open(err, "w") as fh:
        child = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=fh)
        _, status, usage = os.wait4(child.pid, 0)  # this child's own peak memory
    wall = time.perf_counter() - t0
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise SystemExit(f"{condition} failed ({child.returncode}):\n{err.read_text()[-2000:]}")
    m = json.loads((out / "measures.json").read_text())
    return {"wall": wall, "peak_mb": usage.ru_maxrss / 1024, "measures": m}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "scenario", nargs="?", default=str(ROOT / "scenarios/demand/turning_300.toml")
    )
    sumo = [c.name for c in conditions.REGISTRY.values() if c.kind == "sumo"]
    ap.add_argument(
        "--condition", default=conditions.DEFAULT, help="default: the recommended driver"
    )
    ap.add_argument("--baseline", default=sumo[0], help="default: SUMO's first junction model")
    ap.add_argument("--duration", type=float, default=None, help="s (default: the file's)")
    ap.add_argument("--warmup", type=float, default=None, help="s (default: the file's)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    for c in (args.condition, args.baseline):
        conditions.condition(c)  # a clear error for an unknown name
    src = Path(args.scenario).resolve()
    sc = _scenario(src, args.duration, args.warmup)
    runs: dict[str, list[dict]] = {args.condition: [], args.baseline: []}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for r in range(args.repeats):
                for c in runs:
                    runs[c].append(_one(sc, c, Path(tmp) / f"{c}_{r}"))
    finally:
        if sc != src:
            sc.unlink(missing_ok=True)
    sim = {c: v[0]["measures"]["window_end_s"] for c, v in runs.items()}
    print(f"{src.name}, {sim[args.condition]:.0f} s simulated, {args.repeats} runs each")
    print("| condition | wall s (median) | wall per simulated s | peak MB | decisions / sim. s |")
    print("|---|---|---|---|---|")
    for c, v in runs.items():
        wall = statistics.median(x["wall"] for x in v)
        peak = max(x["peak_mb"] for x in v)
        dec = v[0]["measures"].get("decisions_per_s", float("nan"))
        print(f"| {c} | {wall:.1f} | {wall / sim[c]:.4f} | {peak:.0f} | {dec:.1f} |")
    ratios = [a["wall"] / b["wall"] for a, b in zip(*runs.values(), strict=True)]
    print(
        f"wall {args.condition} / {args.baseline}: median {statistics.median(ratios):.2f} "
        f"(pairs: {', '.join(f'{x:.2f}' for x in ratios)})"
    )


if __name__ == "__main__":
    main()
