"""Command line: ``flexbase evaluate`` (the comparison grid) and ``flexbase study`` (the
fixed-weight study). ``python -m flexbase.evaluate`` is the same program.

    flexbase evaluate                                  # configs/evaluate/default.yaml
    flexbase evaluate --maneuvers T Y random:20 --supervisors fixed_1e-2 fuzzy_case1 ppo
    flexbase evaluate --supervisors ppo runs/my_ppo fuzzy_case2     # a trained run directory
    flexbase evaluate --supervisors ppo fixed_0.1 fuzzy_case1 --goal ppo   # + the goal check
    flexbase study                                     # results/study/
    flexbase reproduce                                 # results/reproduce/ (docs/REPRODUCTION.md)

Without a command, ``evaluate`` is run (``flexbase`` alone = ``flexbase evaluate``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from flexbase_env.config import ConfigError, to_dict


def _warn(msg: str) -> None:
    print(f"WARNING: {msg}", file=sys.stderr)


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", help="output directory")
    p.add_argument("--maneuvers", nargs="+", metavar="M", help="T, Y and/or random:N")
    p.add_argument("--laws", nargs="+", metavar="LAW", help="gpm mm1 rpa_de rw_de")
    p.add_argument("--weightings", nargs="+", metavar="W", help="W1 W2 W3")
    p.add_argument("--jobs", type=int, help="worker processes (default: all cores; 1 = in-process)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--rerun", action="store_true", help="recompute runs whose results exist")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="flexbase",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="command", metavar="{evaluate,study,reproduce}")
    ev = sub.add_parser(
        "evaluate",
        help="compare supervisors on maneuvers × laws × weightings",
        description="Run the evaluation grid (the baseline of every maneuver is "
        "always included) and write the metrics table (CSV, Markdown), "
        "the plots and the resolved config.",
    )
    ev.add_argument(
        "--config",
        help="evaluate YAML (default configs/evaluate/default.yaml; "
        "its keys override the default's)",
    )
    ev.add_argument(
        "--supervisors",
        nargs="+",
        metavar="SPEC",
        help="names of configs/supervisors/*.yaml, fixed_<gamma>, supervisor YAML "
        "files or trained run directories",
    )
    ev.add_argument(
        "--goal",
        metavar="NAME",
        help="also report the goal check of this supervisor against every other "
        "one (flexbase.evaluate.goal), written to goal.md",
    )
    ev.add_argument("--seed", type=int, help="seed of random:N (default 2026)")
    ev.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    _add_common(ev)
    st = sub.add_parser(
        "study",
        help="the fixed-weight study (baseline + 4 laws × 10 γ × 3 W × T, Y)",
        description="Fixed-weight study of the thesis' §6.",
    )
    _add_common(st)
    st.add_argument(
        "--metric",
        default="Ef_integral_norm",
        help="figure printed in the γ tables (default Ef_integral_norm)",
    )
    rp = sub.add_parser(
        "reproduce",
        help="the thesis' studies per profile, claim by claim",
        description="Run the studies of §6-§7 for named profiles of "
        "configs/profiles/ plus a robustness scan over seeded poses; "
        "write results/reproduce/findings.md.",
    )
    rp.add_argument("--out", default="results/reproduce", help="output directory")
    rp.add_argument(
        "--profiles",
        nargs="+",
        metavar="NAME",
        help="profiles (default: v0 thesis thesis_coupled thesis_fit)",
    )
    rp.add_argument(
        "--scan-profiles",
        nargs="*",
        metavar="NAME",
        help="profiles that get the robustness scan (default: v0 thesis)",
    )
    rp.add_argument(
        "--poses", type=int, default=30, help="poses of the robustness scan (default 30)"
    )
    rp.add_argument("--pose-seed", type=int, default=2026, help="seed of the pose draw")
    rp.add_argument("--jobs", type=int, help="worker processes (default: all cores)")
    rp.add_argument("--no-progress", action="store_true", help="no progress bar")
    rp.add_argument("--rerun", action="store_true", help="recompute runs whose results exist")
    return ap


def check_writable(out: Path) -> None:
    """``--out`` (and its ``runs/``) can be created and written: checked before any run."""
    import tempfile

    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot write there ({exc.strerror or exc})") from None


def cmd_evaluate(args: argparse.Namespace) -> int:
    from flexbase.supervisors.registry import supervisor_name

    from .config import load_evaluate_config
    from .grid import build_grid
    from .pool import run_grid
    from .report import write_report

    cfg = load_evaluate_config(
        args.config,
        supervisors=args.supervisors,
        maneuvers=args.maneuvers,
        laws=args.laws,
        weightings=args.weightings,
        jobs=args.jobs,
        out=args.out,
        random_seed=args.seed,
        plots=False if args.no_plots else None,
        progress=False if args.no_progress else None,
    )
    out = Path(cfg.out)
    check_writable(out)
    specs, skipped = build_grid(
        cfg.supervisors,
        cfg.maneuvers,
        cfg.laws,
        cfg.weightings,
        cfg.env,
        cfg.random_seed,
        warn=_warn,
        progress=cfg.progress,
    )
    t0 = time.perf_counter()
    grid = run_grid(specs, out, jobs=cfg.jobs, progress=cfg.progress, rerun=args.rerun)
    resolved = {
        "supervisors": {
            s.supervisor: {"config": s.supervisor_config, "files": s.supervisor_files}
            for s in specs
            if not s.is_baseline
        },
        "skipped_supervisors": skipped,
        "maneuvers": [to_dict(m) for m in dict.fromkeys(s.maneuver for s in specs)],
        "maneuver_specs": list(cfg.maneuvers),
        "laws": list(cfg.laws),
        "weightings": list(cfg.weightings),
        "env_overrides": dict(cfg.env),
        "env_config": (
            {k: v for k, v in to_dict(specs[0].env_config).items() if k not in ("law", "weighting")}
            if specs
            else None
        ),
        "random_seed": cfg.random_seed,
        "jobs": cfg.jobs if cfg.jobs is not None else os.cpu_count(),
        "out": str(out),
        "runs": len(specs),
    }
    rep = write_report(
        grid.ok, out, resolved, plots=cfg.plots, also_written=[out / "goal.md"] if args.goal else ()
    )
    wall = time.perf_counter() - t0
    print(rep["markdown"])
    if rep["aggregate_markdown"]:
        print(
            "\nRandom maneuvers (means over the completed runs; unstable runs excluded, "
            "see 'stable on'):"
        )
        print(rep["aggregate_markdown"])
    p = rep["paths"]
    print(
        f"\n{len(specs)} runs: {grid.executed} simulated, {grid.reused} reused from {out / 'runs'}, "
        f"{len(grid.failures)} failed; {wall:.1f} s"
    )
    print(f"table: {p['csv']} and {p['markdown']}")
    if p["plots"]:
        print(f"plots: {len(p['plots'])} PNG in {out / 'plots'} (e.g. {p['plots'][0].name})")
    print(f"resolved config: {p['config']}")
    if args.goal:
        from .goal import goal_check

        goal = goal_check(grid.ok, supervisor_name(args.goal))
        (out / "goal.md").write_text(goal["markdown"] + "\n")
        print(f"\n{goal['markdown']}\n\ngoal check: {out / 'goal.md'}")
    for name, why in skipped.items():
        _warn(f"supervisor {name!r} was skipped: {why}")
    if grid.failures:
        for msg in grid.failures.values():
            print(f"FAILED: {msg}", file=sys.stderr)
        return 1
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from flexbase_env.metrics import NORMALISED

    from .report import markdown_table
    from .study import STUDY_LAWS, STUDY_WEIGHTINGS, pivot, study

    allowed = sorted({f"{k}_norm" for k in NORMALISED} | set(NORMALISED))
    if args.metric not in allowed:
        raise ConfigError(f"--metric: must be one of {allowed}, got {args.metric!r}")
    out = Path(args.out or "results/study")
    t0 = time.perf_counter()
    rows, grid = study(
        out,
        jobs=args.jobs,
        maneuvers=tuple(args.maneuvers or ("T", "Y")),
        laws=tuple(args.laws or STUDY_LAWS),
        weightings=tuple(args.weightings or STUDY_WEIGHTINGS),
        progress=not args.no_progress,
        rerun=args.rerun,
    )
    wall = time.perf_counter() - t0
    for m in dict.fromkeys(r["maneuver"] for r in rows):
        base = next(r for r in rows if r["maneuver"] == m and r["law"] == "baseline")
        print(
            f"\nManeuver {m}: {args.metric} (1 = baseline; baseline Ef_integral = "
            f"{base['Ef_integral']:.4g} J·s, peak speed {base['peak_speed']:.4g} deg/s); "
            "U@t = unstable at t s"
        )
        h, b = pivot(rows, m, args.metric)
        print(markdown_table(h, b, [False, False] + [True] * (len(h) - 2)))
    print(
        f"\n{len(rows)} runs: {grid.executed} simulated, {grid.reused} reused; "
        f"wall {wall:.1f} s (grid {grid.wall_s:.1f} s)"
    )
    print(f"tables: {out / 'study.csv'} and {out / 'study.md'}; per-run results in {out / 'runs'}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from .reproduce import DEFAULT_PROFILES, DEFAULT_SCAN_PROFILES, reproduce

    if args.poses < 0:
        raise ConfigError(f"--poses: must be an integer >= 0, got {args.poses}")
    res = reproduce(
        args.out,
        tuple(args.profiles or DEFAULT_PROFILES),
        tuple(DEFAULT_SCAN_PROFILES if args.scan_profiles is None else args.scan_profiles),
        n_poses=args.poses,
        pose_seed=args.pose_seed,
        jobs=args.jobs,
        progress=not args.no_progress,
        rerun=args.rerun,
    )
    print(res["markdown"])
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    ap = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in ("evaluate", "study", "reproduce", "-h", "--help"):
        argv = ["evaluate", *argv]  # the main job is the default command
    args = ap.parse_args(argv)
    try:
        if args.command == "evaluate":
            return cmd_evaluate(args)
        if args.command == "reproduce":
            return cmd_reproduce(args)
        return cmd_study(args)
    except ConfigError as exc:
        print(f"flexbase {args.command}: configuration error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "\ninterrupted: finished runs are kept; rerun the same command to continue",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":
    sys.exit(main())
