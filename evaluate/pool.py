"""Run many specs: reuse stored results, simulate the missing ones in worker processes."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import run as _run
from .spec import RunSpec
from .store import load_result, result_path


@dataclass
class GridResult:
    """Results in spec order (None where a run failed), what was executed/reused/failed."""

    results: list[dict[str, Any] | None]
    executed: int = 0
    reused: int = 0
    failures: dict[str, str] = field(default_factory=dict)  # key -> error text
    wall_s: float = 0.0

    @property
    def ok(self) -> list[dict[str, Any]]:
        return [r for r in self.results if r is not None]


#: how often a worker checks that its parent is still alive (s)
PARENT_POLL_S = 0.5


def _exit_with_parent(parent: int) -> None:
    """Daemon thread of a worker: exit as soon as the parent is gone (reparented), so a SIGKILL
    of ``flexbase evaluate`` leaves no idle workers (nor, once they are gone, the resource
    tracker, which exits when its last client does)."""
    while True:
        time.sleep(PARENT_POLL_S)
        if os.getppid() != parent:
            os._exit(1)


def _init_worker(parent: int | None = None) -> None:
    # 2 shared cores: keep BLAS/torch single-threaded inside each worker process.
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    if parent is not None:
        import threading

        threading.Thread(
            target=_exit_with_parent, args=(parent,), daemon=True, name="exit-with-parent"
        ).start()
    import flexbase_env  # noqa: F401  (import + load the cached numba kernels once)


def _pool_execute(spec: RunSpec, runs_dir: str) -> dict[str, Any]:
    return _run.execute(spec, runs_dir)


#: most runs stepped together in one batch (bounds the memory of the recorded histories)
MAX_BATCH = 256


def _execute_chunk(specs: Sequence[RunSpec], runs_dir: str) -> list[tuple[Any, Any]]:
    """(result, None) or (None, error) per spec: fixed-γ and fuzzy runs of the chunk together
    on the batched kernel (:func:`flexbase.evaluate.run.execute_batch`); if the batch fails, each run
    alone, so that a failure is recorded against its own run."""
    try:
        return [(r, None) for r in _run.execute_batch(list(specs), runs_dir)]
    except Exception:  # noqa: BLE001 (rerun one by one to find the failing run)
        out = []
        for spec in specs:
            try:
                out.append((_run.execute(spec, runs_dir), None))
            except Exception as exc:  # noqa: BLE001
                out.append((None, exc))
        return out


def _chunks(indices: list[int], parts: int) -> list[list[int]]:
    """``indices`` in at least ``parts`` chunks of at most MAX_BATCH, sizes balanced."""
    if not indices:
        return []
    n = max(parts, -(-len(indices) // MAX_BATCH))
    return [c for c in (indices[k::n] for k in range(n)) if c]


def matches(result: dict[str, Any], spec: RunSpec) -> bool:
    """True if a stored result is the run ``spec`` asks for: same stored spec (which holds the
    result version) and key, with metrics and histories (the cache does not trust file names)."""
    return (
        result.get("key") == spec.key
        and result.get("spec") == spec.as_dict()
        and isinstance(result.get("metrics"), dict)
        and bool(result["metrics"])
        and isinstance(result.get("history"), dict)
    )


def run_grid(
    specs: Sequence[RunSpec],
    out_dir: str | Path,
    jobs: int | None = None,
    progress: bool = True,
    rerun: bool = False,
) -> GridResult:
    """Run ``specs`` (from :func:`flexbase.evaluate.grid.build_grid` / :func:`flexbase.evaluate.spec.resolve_spec`),
    storing each result in ``<out_dir>/runs/<key>.json``; runs whose file exists are reused
    (``rerun=True`` recomputes them). ``jobs``: worker processes (default ``os.cpu_count()``);
    ``jobs=1`` runs in this process. A failing run is recorded in ``failures`` (its file is not
    written) and the others go on."""
    from tqdm.auto import tqdm

    t0 = time.perf_counter()
    runs_dir = Path(out_dir) / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    results: list[dict[str, Any] | None] = [None] * len(specs)
    pending: list[int] = []
    seen: dict[str, int] = {}
    dups: list[tuple[int, int]] = []
    for i, s in enumerate(specs):
        if s.key in seen:  # identical run listed twice: run once
            dups.append((i, seen[s.key]))
            continue
        seen[s.key] = i
        r = None if rerun else load_result(result_path(runs_dir, s.key))
        if r is not None and not matches(r, s):
            r = None  # another run's file, a hollow one or another result version: recompute
        if r is not None:
            results[i] = r
        else:
            pending.append(i)
    out = GridResult(results, reused=len(seen) - len(pending))
    jobs = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if jobs < 1:
        raise ValueError(f"jobs: must be >= 1, got {jobs}")
    bar = tqdm(
        total=len(pending),
        desc="runs",
        unit="run",
        disable=not progress or not pending,
        file=sys.stderr,
        dynamic_ncols=True,
    )

    def done(i: int, res: dict | None, err: BaseException | None) -> None:
        if err is not None:
            out.failures[specs[i].key] = f"{specs[i].describe()}: {type(err).__name__}: {err}"
        else:
            results[i] = res
            out.executed += 1
        bar.update(1)

    # fixed-γ and fuzzy runs go in batches on the batched kernel, the others one by one
    batched = [i for i in pending if specs[i].supervisor_config.get("type") in _run.BATCHED_TYPES]
    in_batch = set(batched)
    single = [i for i in pending if i not in in_batch]
    parts = 1 if jobs == 1 else jobs
    chunks = _chunks(batched, parts)

    def chunk_done(chunk: list[int], outs) -> None:
        for i, (res, err) in zip(chunk, outs, strict=True):
            done(i, res, err)

    try:
        if jobs == 1 or len(pending) <= 1:
            import flexbase_env  # noqa: F401

            for chunk in chunks:
                chunk_done(chunk, _execute_chunk([specs[i] for i in chunk], str(runs_dir)))
            for i in single:
                try:
                    res = _run.execute(specs[i], runs_dir)
                except Exception as exc:  # noqa: BLE001 (recorded, reported by the caller)
                    done(i, None, exc)
                else:
                    done(i, res, None)
        else:
            import multiprocessing as mp

            # spawn: fresh interpreters (no fork of a parent that may hold torch/OpenMP threads)
            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(
                max_workers=min(jobs, len(pending)),
                mp_context=ctx,
                initializer=_init_worker,
                initargs=(os.getpid(),),
            ) as pool:
                futs = {
                    pool.submit(_execute_chunk, [specs[i] for i in c], str(runs_dir)): c
                    for c in chunks
                }
                futs.update(
                    {pool.submit(_pool_execute, specs[i], str(runs_dir)): i for i in single}
                )
                try:
                    for f in as_completed(futs):
                        exc = f.exception()
                        target = futs[f]
                        if isinstance(target, list):  # a chunk of batched runs
                            if exc is not None:
                                chunk_done(target, [(None, exc)] * len(target))
                            else:
                                chunk_done(target, f.result())
                        else:
                            done(target, None if exc else f.result(), exc)
                except BaseException:
                    for f in futs:
                        f.cancel()
                    raise
    finally:
        bar.close()
    for i, j in dups:
        results[i] = results[j]
    out.wall_s = time.perf_counter() - t0
    return out
