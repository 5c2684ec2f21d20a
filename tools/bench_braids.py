"""Benchmark of the braid core (issue: foundation). Prints medians over repeats.

(a) Garside normal forms of 10,000 random words, n = 4, length 10 (the memo of
    normal forms is cleared before each repeat, so every word is computed; the
    memo of left-weighted simple pairs is kept, as in a long run);
(b) braids_from_trajectories + grouping into a dict, R = 432 rollouts, T = 100,
    n = 4, random smooth paths that cross a few times each.

Run:  .venv/bin/python tools/bench_braids.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from braid_controller.braids import Braid, braids_from_trajectories, garside


def random_words(rng: np.random.Generator, count: int, n: int, length: int) -> list[tuple]:
    gens = rng.integers(1, n, size=(count, length)) * rng.choice((-1, 1), size=(count, length))
    return [tuple(row) for row in gens.tolist()]


def smooth_paths(rng: np.random.Generator, R: int, T: int, n: int) -> np.ndarray:
    t = np.linspace(0, 1, T)[None, :, None]
    phase = rng.uniform(0, 2 * np.pi, (R, 1, n))
    freq = rng.uniform(0.3, 1.5, (R, 1, n))
    amp = rng.uniform(0.5, 2.0, (R, 1, n))
    x = np.arange(n)[None, None, :] * 1.5 + amp * np.sin(2 * np.pi * freq * t + phase)
    y = rng.normal(0, 1, (R, 1, n)) + amp * np.cos(2 * np.pi * freq * t + phase)
    return np.stack([x, y], axis=-1)


def bench_normal_forms(repeats: int) -> float:
    rng = np.random.default_rng(0)
    words = random_words(rng, 10_000, 4, 10)
    times = []
    for _ in range(repeats):
        garside.clear_normal_form_cache()
        t0 = time.perf_counter()
        for w in words:
            Braid.unchecked(w, 4).normal_form()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_trajectories(repeats: int) -> tuple[float, float, int]:
    rng = np.random.default_rng(1)
    xy = smooth_paths(rng, 432, 100, 4)
    times = []
    crossings = 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        groups: dict[Braid, int] = {}
        for b in braids_from_trajectories(xy, on_error="none"):
            if b is not None:
                groups[b] = groups.get(b, 0) + 1
        times.append(time.perf_counter() - t0)
        crossings = sum(len(b) for b in groups)
    bs = [b for b in braids_from_trajectories(xy, on_error="none") if b is not None]
    crossings = sum(len(b) for b in bs) / max(len(bs), 1)
    return statistics.median(times), crossings, len(groups)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    a = bench_normal_forms(max(3, args.repeats // 3))
    print(f"(a) normal forms, 10,000 words n=4 len=10: median {a:.3f} s (target <= 0.3 s)")
    b, cr, classes = bench_trajectories(args.repeats)
    print(
        f"(b) braids_from_trajectories + dict, R=432 T=100 n=4: median {b * 1e3:.2f} ms "
        f"(target <= 3 ms; {cr:.1f} crossings per rollout, {classes} classes)"
    )


if __name__ == "__main__":
    main()
