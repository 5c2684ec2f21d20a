"""Sweeps that lose nothing: every finished experiment is stored at once,
atomically (:mod:`sumo_net.study.store`), and a rerun with ``resume`` does only
what is missing. ``results.csv`` is the consolidation of all rows (sorted,
rebuilt after every sweep). Only the process that runs the sweep writes the
store: workers (local processes, one libsumo each, or Dask workers with one
thread) return :class:`~sumo_net.study.experiment.Outcome` objects.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from .experiment import Outcome, run_experiment
from .fingerprint import fingerprints as fingerprints_of
from .scenario import Scenario, load_scenario_ref
from .store import consolidate, row_path, row_state, store_outcome

log = logging.getLogger(__name__)

Task = tuple[str, str, int]  # (scenario file, condition, experiment index)


@dataclass
class SweepSummary:
    """Tasks run, found done and skipped, failed, in all; ``rerun``: of those
    run, how many replaced a stored row (of other inputs, failed, or not a
    row)."""

    done: int
    skipped: int
    failed: int
    total: int
    rerun: int = 0


# Process-local cache keyed by scenario reference and the file's modification
# time and size: a worker validates each file once per sweep, and a file edited
# between two sweeps of one process (jobs = 1 runs in the caller) is read again.
_SCENARIOS: dict[tuple[str, int, int], Scenario] = {}


class _WorkerTerminated(BaseException):
    """SIGTERM in a pool worker: unwinds the run (SUMO closed, its temporary
    folder removed) before the worker exits."""


def _on_worker_sigterm(signum, frame) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a second SIGTERM kills at once
    raise _WorkerTerminated()


#: How often (s) a pool worker checks that the sweep that started it is alive,
#: and how long (s) after finding it gone it waits for its run to stop itself.
ORPHAN_CHECK_S = 1.0
ORPHAN_GRACE_S = 10.0
#: the sweep process that started this pool worker (None outside a pool)
_PARENT: int | None = None


def _worker_init() -> None:
    # A pool worker's default SIGTERM would kill it mid-run, leaving its
    # bj-run-* folder behind (a group kill or a timeout sends SIGTERM to all).
    global _PARENT
    signal.signal(signal.SIGTERM, _on_worker_sigterm)
    # A sweep killed with SIGKILL cannot stop its workers, and nobody would store
    # what they compute: a worker's run stops itself at its next progress call
    # once the parent is gone (a known point of the step loop), and a watchdog
    # terminates a worker that is elsewhere (building a network, starting SUMO).
    _PARENT = os.getppid()
    threading.Thread(target=_watch_parent, args=(_PARENT,), daemon=True).start()


def _stop_if_orphaned(t: float, running: int, arrived: int) -> None:
    """A run's progress hook in a pool worker: unwinds the run (SUMO closed,
    its folder removed) when the sweep that started the worker is gone."""
    if _PARENT is not None and os.getppid() != _PARENT:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # so that _work dies of it at once
        raise _WorkerTerminated()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(ORPHAN_CHECK_S)
    # an asynchronous SIGTERM may land inside a temporary folder's creation or
    # removal: it is the fallback for a worker the progress hook did not stop
    time.sleep(ORPHAN_GRACE_S)
    os.kill(os.getpid(), signal.SIGTERM)


def _work(task: Task) -> Outcome:
    """Run one task in a worker process."""
    path, condition, index = task
    st = os.stat(path.partition("#")[0])
    key = (path, st.st_mtime_ns, st.st_size)
    sc = _SCENARIOS.get(key)
    if sc is None:
        sc = _SCENARIOS[key] = load_scenario_ref(path)
    try:
        return run_experiment(sc.experiment(index), condition, progress=_stop_if_orphaned)
    except _WorkerTerminated:
        # cleaned up on the way here: now die of the SIGTERM (its default is back)
        # rather than take the next queued task
        os.kill(os.getpid(), signal.SIGTERM)
        raise


def _progress(total: int, desc: str):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=total, desc=desc, unit="run", smoothing=0.05, dynamic_ncols=True)


def run_tasks(
    tasks: Sequence[tuple[str, str, str, int]],
    out: Path,
    *,
    jobs: int = 1,
    resume: bool = False,
    executor: str = "local",
    scheduler: str | None = None,
    progress: bool = True,
) -> SweepSummary:
    """Run ``tasks`` ((scenario name, scenario file, condition, index)) into
    ``out``. With ``resume`` a stored row of the same inputs (its fingerprint,
    :mod:`~sumo_net.study.fingerprint`) that did not fail is kept and skipped,
    any other stored row is run again and replaced; without it, a store that
    already has rows for these tasks is refused (nothing is lost)."""
    out = Path(out)
    fingerprints = fingerprints_of(tasks)
    todo, existing, rerun = _pending(tasks, out, resume, fingerprints)
    log.info(
        "%d tasks: %d already stored, %d to run (%s, jobs=%d)",
        len(tasks),
        existing,
        len(todo),
        executor,
        jobs,
    )
    failed = 0
    bar = _progress(len(todo), out.name) if progress and todo else None
    try:
        for outcome in _execute(todo, jobs, executor, scheduler):
            row = outcome.row
            row["fingerprint"] = fingerprints[(row["scenario"], row["condition"], row["index"])]
            store_outcome(out, outcome)
            failed += outcome.failed
            _log_outcome(outcome.row)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(failed=failed, refresh=False)
    finally:
        if bar is not None:
            bar.close()
        consolidate(out)
    return SweepSummary(len(todo), existing, failed, len(tasks), rerun)


def _pending(
    tasks: Sequence[tuple[str, str, str, int]],
    out: Path,
    resume: bool,
    fingerprints: dict[tuple[str, str, int], str],
) -> tuple[list[Task], int, int]:
    """The tasks to run, how many are stored and done, and how many stored rows
    the run replaces (other inputs, failed, not a row); a store that already
    has rows for these tasks is refused unless ``resume`` (nothing is lost)."""
    todo: list[Task] = []
    done = 0
    found: dict[str, int] = {}
    for name, path, cond, idx in tasks:
        state = row_state(row_path(out, name, cond, idx), fingerprints[(name, cond, idx)])
        if state == "done":
            done += 1
            continue
        if state != "missing":
            found[state] = found.get(state, 0) + 1
        todo.append((str(path), cond, idx))
    stored = done + sum(found.values())
    if stored and not resume:
        raise FileExistsError(
            f"{out} already holds {stored} of these results; rerun with --resume to "
            "finish the sweep, or choose another --out"
        )
    if found:
        what = ", ".join(f"{n} {k}" for k, n in sorted(found.items()))
        log.warning("%s: rerunning %d stored rows (%s)", out, sum(found.values()), what)
    return todo, done, sum(found.values())


def _log_outcome(row: dict) -> None:
    """A failed experiment as a warning (the sweep goes on), a finished one at debug."""
    if row.get("error"):
        log.warning(
            "%s %s #%d failed: %s", row["scenario"], row["condition"], row["index"], row["error"]
        )
    else:
        log.debug(
            "%s %s #%d done in %.2f s",
            row["scenario"],
            row["condition"],
            row["index"],
            row["wall_time"],
        )


def _execute(
    tasks: list[Task], jobs: int, executor: str, scheduler: str | None
) -> Iterable[Outcome]:
    if not tasks:
        return
    if executor == "dask":
        yield from _execute_dask(tasks, scheduler)
        return
    if executor != "local":
        raise ValueError(f"executor must be 'local' or 'dask', got {executor!r}")
    if jobs <= 1:
        for t in tasks:
            yield _work(t)
        return
    import multiprocessing as mp

    # spawn: every worker owns a fresh libsumo (one simulation per process)
    with ProcessPoolExecutor(
        max_workers=jobs, mp_context=mp.get_context("spawn"), initializer=_worker_init
    ) as pool:
        futures = [pool.submit(_work, t) for t in tasks]
        try:
            for f in as_completed(futures):
                yield f.result()
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def _execute_dask(tasks: list[Task], scheduler: str | None) -> Iterable[Outcome]:
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed
    except ImportError as exc:
        raise RuntimeError(
            "the dask executor needs the optional extra: pip install 'braid-junctions[dask]'"
        ) from exc
    cluster = None
    if scheduler in (None, "", "local"):
        # one thread per worker: libsumo holds one simulation per process
        cluster = LocalCluster(
            n_workers=max(os.cpu_count() or 1, 1),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = client.map(_work, tasks, pure=False)
        for f in dask_completed(futures):
            yield f.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
