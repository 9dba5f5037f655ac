"""Table VI as evidence about the unknown initial pose.

For each seeded feasible pose of the robustness scan (``flexbase.evaluate.reproduce.scan_poses``, same
seed and ranges) run the 32 fuzzy points of Table VI's grid on trajectory Y (RW-DE; Table V's
4 cases × 145/135/90/45 °/s × W1, W3) and count the points whose normalised e, CE and peak
joint speed lie inside Table VI's ranges (e 0.65–0.97, CE 1.4–3.4, peak 0.29–0.99). Runs go
through the harness (parallel, cached under results/table6_fit/). Too slow for the 10-minute
``flexbase reproduce`` (≈ 32 fuzzy episodes per pose and profile), so its output is committed
as ``benchmarks/data/table6_fit.json`` and cited in docs/REPRODUCTION.md.

    python benchmarks/table6_fit.py [--poses 30] [--profiles v0 thesis] [--jobs 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from flexbase.evaluate.pool import run_grid
from flexbase.evaluate.reproduce import (
    FUZZY_CASES,
    FUZZY_LIMITS,
    TABLE6,
    SpecSet,
    _index,
    _rows_for,
    _strip_pose,
    load_profile,
    scan_poses,
    table6_points,
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--poses", type=int, default=30)
    ap.add_argument("--pose-seed", type=int, default=2026)
    ap.add_argument("--profiles", nargs="+", default=["v0", "thesis"])
    ap.add_argument("--jobs", type=int)
    ap.add_argument("--out", default="results/table6_fit")
    ap.add_argument("--data", default=str(Path(__file__).parent / "data" / "table6_fit.json"))
    args = ap.parse_args()

    t0 = time.perf_counter()
    report = {
        "ranges": TABLE6,
        "pose_seed": args.pose_seed,
        "points": "[W, limit deg/s, case, e_norm, CE_norm, peak_speed_norm, inside]; None = unstable",
        "profiles": {},
    }
    for name in args.profiles:
        prof = load_profile(name)
        poses = scan_poses(args.poses, args.pose_seed, prof)
        sets = []
        for i, p in enumerate(poses):
            ss = SpecSet(prof, prof.model_config(base_nominal_deg=p["base_deg"]))
            man = dataclasses.replace(
                prof.maneuver("Y", robot_initial_deg=p["theta0_deg"]), name=f"Y@p{i:02d}"
            )
            for w in ("W1", "W3"):
                for lim in FUZZY_LIMITS:
                    for c in FUZZY_CASES:
                        ss.add(
                            man,
                            "rw_de",
                            w,
                            f"fuzzy_case{c}@{lim:g}",
                            {"joint_speed_limit_deg_s": lim},
                        )
            sets.append(ss)
        specs = [s for ss in sets for s in ss.specs.values()]
        grid = run_grid(specs, args.out, jobs=args.jobs, progress=False)
        if grid.failures:
            raise RuntimeError("table6_fit: failed runs:\n  " + "\n  ".join(grid.failures.values()))
        by_key = {r["key"]: r for r in grid.ok}
        rows_out = []
        for i, (p, ss) in enumerate(zip(poses, sets, strict=True)):
            pts, inside = table6_points(_index(_strip_pose(_rows_for(by_key, ss.specs))), "Y")
            rows_out.append(
                {
                    "pose": i,
                    **p,
                    "inside": inside,
                    "n": len(pts),
                    "points": [
                        [
                            q["W"],
                            q["limit"],
                            q["case"],
                            *(None if q[k] is None else round(q[k], 3) for k in TABLE6),
                            q["inside"],
                        ]
                        for q in pts
                    ],
                }
            )
            print(
                f"{name} pose {i:2d} θ0={p['theta0_deg']} base={p['base_deg']}: {inside}/{len(pts)} inside"
            )
        best = max(rows_out, key=lambda r: r["inside"])
        report["profiles"][name] = {
            "poses": rows_out,
            "best_pose": best["pose"],
            "best_inside": best["inside"],
        }
        print(
            f"{name}: best pose {best['pose']} with {best['inside']}/{best['n']} points inside; "
            f"{grid.executed} runs executed, {grid.reused} reused"
        )
    Path(args.data).parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(report, separators=(",", ":"))
    Path(args.data).write_text(text.replace(',{"pose"', ',\n{"pose"') + "\n")
    print(f"wrote {args.data} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":  # the harness spawns worker processes
    main()
