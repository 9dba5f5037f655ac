"""Tables (CSV, Markdown, terminal), the random-set aggregate, plots and the resolved config.

Normalisation (the thesis' §6): every figure of :data:`flexbase_env.metrics.NORMALISED` is
divided by the same figure of the baseline run (law ``baseline``, u = 0) of the same maneuver
and env settings, so the baseline row is 1 and values above 1 are worse than the baseline.
A run that went unstable ended early: its figures cover only the time up to the instability,
so it is never counted as a reduction. Its normalised cells are empty (the raw figures stay in
the CSV with the ``unstable`` flag and ``t_unstable``), the tables and plot legends mark it, and
aggregates are taken over the runs a supervisor completed, with a "stable on k/N" count.
"""

from __future__ import annotations

import csv
import math
import re
from collections import OrderedDict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from flexbase_env.config import write_yaml
from flexbase_env.metrics import NORMALISED, EpisodeMetrics, normalise

from .supervisor_spec import BASELINE

#: raw metrics kept in the CSV
RAW = ("e", "CE", "CE_episode", "peak_speed", "Ef_peak", "Ef_final", "Ef_integral", "Ef_mean")
#: (column key, header) of the Markdown / terminal table
TABLE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("maneuver", "maneuver"),
    ("law", "law"),
    ("weighting", "W"),
    ("supervisor", "supervisor"),
    ("unstable_text", "unstable"),
    ("e_norm", "e_norm"),
    ("CE_norm", "CE_norm"),
    ("peak_speed", "peak_speed (deg/s)"),
    ("peak_speed_norm", "peak_speed_norm"),
    ("Ef_integral", "Ef_integral (J·s)"),
    ("Ef_integral_norm", "Ef_integral_norm"),
    ("Ef_peak_norm", "Ef_peak_norm"),
    ("Ef_final_norm", "Ef_final_norm"),
)
CSV_COLUMNS = (
    "maneuver",
    "law",
    "weighting",
    "supervisor",
    "gamma",
    "unstable",
    "t_unstable",
    "termination_reason",
    "n_steps",
    *RAW,
    *(f"{k}_norm" for k in NORMALISED),
    "key",
)
AGG_NORM = (
    "e_norm",
    "CE_norm",
    "peak_speed_norm",
    "Ef_integral_norm",
    "Ef_peak_norm",
    "Ef_final_norm",
)
#: normalised figure keys (emptied for an unstable run)
NORM_KEYS = tuple(f"{k}_norm" for k in NORMALISED)
RANDOM_PREFIX = "random_"


def _metrics(result: Mapping[str, Any]) -> EpisodeMetrics:
    m = dict(result["metrics"])
    m["t_unstable"] = float("nan") if m.get("t_unstable") is None else m["t_unstable"]
    return EpisodeMetrics(**m)


def metric_rows(results: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per result (spec order kept), with the raw and the baseline-normalised figures.
    Raises ValueError if a result has no baseline of its group among ``results``."""
    results = list(results)
    base = {r["spec"]["group"]: _metrics(r) for r in results if r["spec"]["law"] == BASELINE}
    rows = []
    for r in results:
        s = r["spec"]
        if s["group"] not in base:
            raise ValueError(
                f"no baseline run for maneuver {s['maneuver']['name']!r} "
                f"(group {s['group']}) among the results"
            )
        m = _metrics(r)
        cfg = s["supervisor_config"]
        row: dict[str, Any] = {
            "maneuver": s["maneuver"]["name"],
            "law": s["law"],
            "weighting": "-" if s["law"] == BASELINE else s["weighting"],
            "supervisor": s["supervisor"],
            "gamma": cfg.get("gamma") if cfg.get("type") == "fixed" else None,
            "unstable": m.unstable,
            "t_unstable": m.t_unstable if m.unstable else None,
            "termination_reason": m.termination_reason,
            "n_steps": m.n_steps,
            "key": r["key"],
            "group": s["group"],
        }
        row.update({k: getattr(m, k) for k in RAW})
        row.update(normalise(m, base[s["group"]]))
        if m.unstable:  # truncated figures: never a reduction
            row.update({k: None for k in NORM_KEYS})
        row["unstable_text"] = f"yes @{m.t_unstable:.2f} s" if m.unstable else "no"
        rows.append(row)
    return rows


# ------------------------------------------------------------------------------ formatting
def fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "nan"
        if v == 0:
            return "0"
        a = abs(v)
        if a >= 1e5 or a < 1e-3:
            return f"{v:.{digits - 1}e}"
        return f"{v:.{digits}g}"
    return str(v)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[str]], align_right=None) -> str:
    """A padded GitHub Markdown table (readable as plain text too)."""
    cols = (
        list(zip(*([list(headers)] + [list(r) for r in rows]), strict=True))
        if rows
        else [[h] for h in headers]
    )
    widths = [max(len(str(c)) for c in col) for col in cols]
    align_right = align_right or [False] * len(headers)

    def line(cells):
        out = []
        for c, w, r in zip(cells, widths, align_right, strict=True):
            out.append(str(c).rjust(w) if r else str(c).ljust(w))
        return "| " + " | ".join(out) + " |"

    sep = (
        "|"
        + "|".join(
            ("-" * (w + 1) + ":") if r else ("-" * (w + 2))
            for w, r in zip(widths, align_right, strict=True)
        )
        + "|"
    )
    return "\n".join([line(headers), sep] + [line(r) for r in rows])


def metrics_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    headers = [h for _, h in TABLE_COLUMNS]
    body = [[fmt(r[k]) for k, _ in TABLE_COLUMNS] for r in rows]
    right = [
        k not in ("maneuver", "law", "weighting", "supervisor", "unstable_text")
        for k, _ in TABLE_COLUMNS
    ]
    return markdown_table(headers, body, right)


def write_csv(path: str | Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow(
                [
                    "" if r.get(c) is None else (repr(r[c]) if isinstance(r[c], float) else r[c])
                    for c in columns
                ]
            )
    return path


# ------------------------------------------------------------------------------ random set
def random_aggregate(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per (law, weighting, supervisor) over the random maneuvers (``random_*``): the number of
    maneuvers, how many went unstable, "stable on k/N", the mean of each normalised figure over
    the runs the supervisor completed (unstable runs excluded: NaN if none completed) and the
    largest peak joint speed (deg/s) of the completed runs."""
    groups: OrderedDict[tuple, list] = OrderedDict()
    for r in rows:
        if str(r["maneuver"]).startswith(RANDOM_PREFIX):
            groups.setdefault((r["law"], r["weighting"], r["supervisor"]), []).append(r)
    out = []
    for (law, w, sup), rs in groups.items():
        agg: dict[str, Any] = {
            "maneuvers": f"random ({len(rs)})",
            "law": law,
            "weighting": w,
            "supervisor": sup,
            "n": len(rs),
            "n_unstable": sum(bool(r["unstable"]) for r in rs),
        }
        ok = [r for r in rs if not r["unstable"]]
        agg["stable"] = f"{len(ok)}/{len(rs)}"
        for k in AGG_NORM:
            v = np.array([np.nan if r[k] is None else r[k] for r in ok], dtype=float)
            agg[f"mean_{k}"] = float(np.nanmean(v)) if np.any(np.isfinite(v)) else float("nan")
        agg["max_peak_speed"] = float(max(r["peak_speed"] for r in ok)) if ok else float("nan")
        out.append(agg)
    return out


AGG_COLUMNS = (
    "maneuvers",
    "law",
    "weighting",
    "supervisor",
    "n",
    "n_unstable",
    "stable",
    *(f"mean_{k}" for k in AGG_NORM),
    "max_peak_speed",
)


def aggregate_markdown(agg: Sequence[Mapping[str, Any]]) -> str:
    headers = [
        "maneuvers",
        "law",
        "W",
        "supervisor",
        "n",
        "unstable",
        "stable on",
        *(f"mean {k} (stable runs)" for k in AGG_NORM),
        "max peak_speed (deg/s, stable runs)",
    ]
    body = [[fmt(a[c]) for c in AGG_COLUMNS] for a in agg]
    right = [False] * 4 + [True] * (len(headers) - 4)
    return markdown_table(headers, body, right)


# ------------------------------------------------------------------------------ plots
def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def plot_results(
    results: Sequence[Mapping[str, Any]],
    plots_dir: str | Path,
    speed_limit_deg_s: float | None = None,
) -> list[Path]:
    """One PNG per (maneuver, law, weighting) with every supervisor and the maneuver's baseline:
    E_f(t), γ(t) and max_i |θ̇_i|(t) on three stacked axes. Returns the files written."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plots_dir = Path(plots_dir)
    plots_dir.mkdir(parents=True, exist_ok=True)
    base = {r["spec"]["group"]: r for r in results if r["spec"]["law"] == BASELINE}
    figs: OrderedDict[tuple, list] = OrderedDict()
    for r in results:
        s = r["spec"]
        if s["law"] != BASELINE:
            figs.setdefault(
                (s["maneuver"]["name"], s["law"], s["weighting"], s["group"]), []
            ).append(r)
    written = []
    for (man, law, w, group), rs in figs.items():
        fig, axes = plt.subplots(3, 1, figsize=(8, 8.5), sharex=True)
        runs = ([base[group]] if group in base else []) + rs
        for r in runs:
            h = r["history"]
            t = np.asarray(h["t"], dtype=float)
            is_base = r["spec"]["law"] == BASELINE
            label = "baseline (u = 0)" if is_base else r["spec"]["supervisor"]
            if r["metrics"]["unstable"]:
                label += f" (unstable @{r['metrics']['t_unstable']:.2f} s)"
            style = dict(color="k", ls="--", lw=1.2) if is_base else dict(lw=1.2)
            (ln,) = axes[0].plot(t, np.asarray(h["E_f"], dtype=float), label=label, **style)
            if not is_base:
                g = np.clip(np.asarray(h["gamma"], dtype=float), 1e-6, 1.0)
                axes[1].plot(t, g, color=ln.get_color(), lw=1.2)
            axes[2].plot(
                t,
                np.asarray(h["max_speed_deg_s"], dtype=float),
                color=ln.get_color(),
                ls=style.get("ls", "-"),
                lw=1.2,
            )
        lim = speed_limit_deg_s
        if lim is None and runs:
            lim = runs[0]["spec"]["env_config"].get("joint_speed_limit_deg_s")
        if lim:
            axes[2].axhline(lim, color="r", ls=":", lw=1, label=f"limit {lim:g} deg/s")
            axes[2].legend(loc="upper right", fontsize=8)
        axes[0].set_ylabel("base energy $E_f$ (J)")
        axes[1].set_ylabel("weight γ")
        axes[1].set_yscale("log")
        axes[1].set_ylim(5e-7, 2.0)
        axes[2].set_ylabel(r"max$_i\,|\dot\theta_i|$ (deg/s)")
        axes[2].set_xlabel("t (s)")
        for ax in axes:
            ax.grid(True, alpha=0.3)
        axes[0].legend(fontsize=7, ncol=2, loc="upper right")
        fig.suptitle(f"maneuver {man}, law {law}, {w}")
        fig.tight_layout()
        path = plots_dir / f"{_safe(man)}_{_safe(law)}_{_safe(w)}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written


# ------------------------------------------------------------------------------ all outputs
def write_config(path: str | Path, config: Mapping[str, Any]) -> Path:
    return write_yaml(
        path,
        config,
        "Resolved evaluation config (written by flexbase evaluate; "
        "every maneuver with its numbers)",
        flow=None,
    )


#: what a report writes under ``out_dir`` (besides ``plots/*.png``); ``goal.md`` is the CLI's
REPORT_FILES = (
    "metrics.csv",
    "metrics.md",
    "random_aggregate.csv",
    "random_aggregate.md",
    "config.yaml",
    "goal.md",
)


def remove_stale(out_dir: Path, written: Sequence[Path]) -> None:
    """Delete the report products of an earlier run into the same folder that this one did not
    write (plots of maneuvers no longer in the grid, an aggregate without a random set, ...):
    the folder shows only this run's products. ``runs/`` (the cache) is left alone."""
    keep = {Path(p).resolve() for p in written}
    stale = [out_dir / n for n in REPORT_FILES]
    if (out_dir / "plots").is_dir():
        stale += list((out_dir / "plots").glob("*.png"))
    for p in stale:
        if p.is_file() and p.resolve() not in keep:
            p.unlink()


def write_report(
    results: Sequence[Mapping[str, Any]],
    out_dir: str | Path,
    config: Mapping[str, Any] | None = None,
    plots: bool = True,
    also_written: Sequence[Path] = (),
) -> dict[str, Any]:
    """Write ``metrics.csv``, ``metrics.md``, for a random set ``random_aggregate.csv/.md``,
    ``plots/*.png`` and ``config.yaml`` under ``out_dir``, and delete what an earlier report
    there wrote but this one did not (:func:`remove_stale`; ``also_written``: other products of
    this run to keep). Returns the rows, the aggregate, the Markdown text and the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = metric_rows(results)
    md = metrics_markdown(rows)
    paths: dict[str, Any] = {
        "csv": write_csv(out_dir / "metrics.csv", rows, CSV_COLUMNS),
        "markdown": out_dir / "metrics.md",
    }
    agg = random_aggregate(rows)
    text = [
        "# Metrics (normalised by the baseline run of each maneuver)",
        "",
        "CE: eq. (125), mean τᵀτ over the maneuver [0, T_m]; peak_speed: over the whole "
        "episode. Unstable runs: normalised cells empty (figures truncated at the "
        "instability, never a reduction).",
        "",
        md,
        "",
    ]
    if agg:
        amd = aggregate_markdown(agg)
        paths["aggregate_csv"] = write_csv(out_dir / "random_aggregate.csv", agg, AGG_COLUMNS)
        paths["aggregate_markdown"] = out_dir / "random_aggregate.md"
        paths["aggregate_markdown"].write_text(
            "# Random maneuvers: mean of the normalised figures\n\n" + amd + "\n"
        )
        text += [
            "## Random maneuvers (means over the runs each supervisor completed; unstable "
            "runs excluded and counted in 'stable on k/N')",
            "",
            amd,
            "",
        ]
    else:
        amd = ""
    paths["markdown"].write_text("\n".join(text))
    paths["plots"] = plot_results(results, out_dir / "plots") if plots else []
    if config is not None:
        paths["config"] = write_config(out_dir / "config.yaml", config)
    written = [p for k, p in paths.items() if k != "plots"] + list(paths["plots"])
    remove_stale(out_dir, written + list(also_written))
    return {
        "rows": rows,
        "aggregate": agg,
        "markdown": md,
        "aggregate_markdown": amd,
        "paths": paths,
    }
