"""The fixed-weight study of the thesis' Chapter 6: baseline + the laws {GPM, MM1, RPA-DE,
RW-DE} × γ in the thesis set × weightings {W1, W2, W3} × maneuvers {T, Y}
(2 + 4·10·3·2 = 242 episodes).

:func:`run_study` is the programmatic entry (``benchmarks/bench_env.py`` times it);
``flexbase study`` runs it from the command line (results in ``results/study/``).
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from flexbase_env.config import REDUNDANCY_LAWS, WEIGHTINGS

from .grid import build_grid
from .pool import GridResult, run_grid
from .report import CSV_COLUMNS, fmt, markdown_table, metric_rows, write_csv
from .supervisor_spec import BASELINE

#: the thesis' set of fixed weights (§6) and the supervisor config names that hold them
THESIS_GAMMAS: tuple[float, ...] = (1e-5, 1e-3, 1e-2, 5e-2, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)
_NAMES = {
    1e-5: "fixed_1e-5",
    1e-3: "fixed_1e-3",
    1e-2: "fixed_1e-2",
    5e-2: "fixed_5e-2",
    0.1: "fixed_0.1",
    0.25: "fixed_0.25",
    0.5: "fixed_0.5",
    0.75: "fixed_0.75",
    0.9: "fixed_0.9",
    1.0: "fixed_1.0",
}
STUDY_LAWS: tuple[str, ...] = REDUNDANCY_LAWS
STUDY_WEIGHTINGS: tuple[str, ...] = WEIGHTINGS
#: the figures of the pivot tables in study.md (the first is printed)
PIVOT_METRICS = ("Ef_integral_norm", "peak_speed_norm", "e_norm")


def fixed_name(gamma: float) -> str:
    """Supervisor name of a fixed γ (the config file's name for the thesis set)."""
    return _NAMES.get(float(gamma), f"fixed_{float(gamma):g}")


def pivot(
    rows: Sequence[Mapping[str, Any]],
    maneuver: str,
    metric: str = "Ef_integral_norm",
    gammas: Sequence[float] = THESIS_GAMMAS,
) -> tuple[list[str], list[list[str]]]:
    """Law × W rows, γ columns of ``metric`` for one maneuver; an unstable run shows
    ``U@<t>`` (the time of the instability, s) instead of its (truncated) figure."""
    by = {}
    order = []
    for r in rows:
        if r["maneuver"] != maneuver or r["law"] == BASELINE:
            continue
        rk = (r["law"], r["weighting"])
        if rk not in by:
            by[rk] = {}
            order.append(rk)
        by[rk][r["gamma"]] = r
    headers = ["law", "W"] + [f"γ={g:g}" for g in gammas]
    body = []
    for law, w in order:
        cells = [law, w]
        for g in gammas:
            r = by[(law, w)].get(g)
            if r is None:
                cells.append("")
            elif r["unstable"]:
                cells.append(f"U@{r['t_unstable']:.2f}")
            else:
                cells.append(fmt(r[metric], 3))
        body.append(cells)
    return headers, body


def study_tables(
    rows: Sequence[Mapping[str, Any]],
    metrics: Sequence[str] = PIVOT_METRICS,
    gammas: Sequence[float] = THESIS_GAMMAS,
) -> str:
    """The Markdown text of the pivot tables, per maneuver and metric."""
    mans = list(dict.fromkeys(r["maneuver"] for r in rows))
    out = []
    for metric in metrics:
        for m in mans:
            base = next(r for r in rows if r["maneuver"] == m and r["law"] == BASELINE)
            h, b = pivot(rows, m, metric, gammas)
            out.append(
                f"### {m}: {metric}  (baseline: Ef_integral = {fmt(base['Ef_integral'])} J·s, "
                f"peak speed = {fmt(base['peak_speed'])} deg/s, e = {fmt(base['e'])} m; "
                "U@t = unstable at t s)"
            )
            out.append("")
            out.append(markdown_table(h, b, [False, False] + [True] * (len(h) - 2)))
            out.append("")
    return "\n".join(out)


def run_study(
    out_dir: str | Path | None = None,
    jobs: int | None = None,
    maneuvers: Sequence[Any] = ("T", "Y"),
    **kwargs: Any,
) -> list[dict]:
    """Run the fixed-weight study and return its metric rows (see :func:`study`)."""
    return study(out_dir, jobs, maneuvers, **kwargs)[0]


def study(
    out_dir: str | Path | None = None,
    jobs: int | None = None,
    maneuvers: Sequence[Any] = ("T", "Y"),
    laws: Sequence[str] = STUDY_LAWS,
    weightings: Sequence[str] = STUDY_WEIGHTINGS,
    gammas: Sequence[float] = THESIS_GAMMAS,
    env: Mapping[str, Any] | None = None,
    progress: bool = False,
    rerun: bool = False,
    write: bool = True,
) -> tuple[list[dict], GridResult]:
    """Run the fixed-weight study; return its metric rows (see
    :func:`flexbase.evaluate.report.metric_rows`; the baseline row of each maneuver first, normalised
    figures = 1).

    ``out_dir=None`` runs in a temporary directory that is removed afterwards: every episode is
    simulated (what a benchmark wants). With an ``out_dir`` the per-run results are kept in
    ``<out_dir>/runs/`` and reused by the next call (``rerun=True`` recomputes), and
    ``study.csv`` / ``study.md`` are written there (``write=False`` skips them).
    ``jobs``: worker processes (default ``os.cpu_count()``, 1 = in-process). Also returns the
    :class:`flexbase.evaluate.pool.GridResult` (runs executed/reused, wall time).
    """
    for g in gammas:
        if not (isinstance(g, (int, float)) and math.isfinite(g) and 0.0 <= g <= 1.0):
            raise ValueError(f"gammas: each γ must be a number in [0, 1], got {g!r}")
    sups = [fixed_name(g) for g in gammas]
    specs, _ = build_grid(sups, maneuvers, laws, weightings, env)
    if out_dir is None:
        with tempfile.TemporaryDirectory(prefix="flexbase-study-") as tmp:
            grid = run_grid(specs, tmp, jobs=jobs, progress=progress, rerun=True)
    else:
        grid = run_grid(specs, out_dir, jobs=jobs, progress=progress, rerun=rerun)
    if grid.failures:
        raise RuntimeError("study: failed runs:\n  " + "\n  ".join(grid.failures.values()))
    rows = metric_rows(grid.ok)
    if out_dir is not None and write:
        out = Path(out_dir)
        write_csv(out / "study.csv", rows, CSV_COLUMNS)
        (out / "study.md").write_text(
            "# Fixed-weight study (thesis §6), normalised by the baseline run\n\n"
            + study_tables(rows, gammas=gammas)
            + "\n"
        )
    return rows, grid
