"""The goal check of a trained policy as a report over harness rows: the candidate (e.g. the
PPO policy) against every other supervisor of the grid, per maneuver and over the random set.

Qualified: a run counts only if it is stable and its peak robot joint speed is under the limit
(default: the env's ``joint_speed_limit_deg_s``, 135 °/s). The figure compared is the
time-integrated base energy ``Ef_integral`` (lower is better). Competitors are grouped by
their supervisor ``type`` (fixed γ, fuzzy, others); per maneuver the best qualified one of each
group is shown. Over the random maneuvers (``random_*``): on how many the candidate wins, and
the sum of ``Ef_integral`` of each supervisor qualified on every one of them.

The oracle (supervisor type ``oracle``, not causal: it knows the maneuver) is never a
competitor; when it is in the grid each row gets its ``Ef_integral`` and the candidate's
*oracle share* (best competitor − candidate) / (best competitor − oracle): the fraction of the
reduction the oracle finds over the best qualified competitor that the candidate reaches.
"On average" is read two ways, both reported: the mean of the per-maneuver shares (every
maneuver weighs the same; a maneuver where the oracle gains little can dominate it) and the
aggregate share Σ(best − candidate) / Σ(best − oracle) over the same maneuvers (the reductions
in J·s summed, so high-energy maneuvers weigh more); the median beside them.

    flexbase evaluate --supervisors ppo fixed_1e-5 ... fuzzy_case4 --maneuvers T Y random:20 --goal ppo
"""

from __future__ import annotations

import math
import statistics
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any

from flexbase_env.maneuver import RANDOM_PREFIX

from .report import fmt, markdown_table, metric_rows
from .supervisor_spec import BASELINE


def _qualified(row: Mapping[str, Any], limit: float) -> bool:
    return (not row["unstable"]) and row["peak_speed"] < limit


def goal_check(
    results: Sequence[Mapping[str, Any]], candidate: str, speed_limit_deg_s: float | None = None
) -> dict[str, Any]:
    """Per (law, weighting): the candidate's rows against the best qualified competitor of each
    supervisor type, per maneuver, and the random-set summary. Returns ``{"markdown", "groups"}``
    (``groups``: one dict per law/weighting with its ``rows`` and ``random`` summary)."""
    rows = metric_rows(results)
    types = {
        r["spec"]["supervisor"]: r["spec"]["supervisor_config"].get("type", "other")
        for r in results
    }
    limits = {
        r["spec"]["group"]: r["spec"]["env_config"]["joint_speed_limit_deg_s"] for r in results
    }
    if candidate not in types:
        raise ValueError(
            f"goal: supervisor {candidate!r} is not among the results "
            f"({sorted(s for s in types if s != BASELINE)})"
        )
    oracles = [s for s, t in types.items() if t == "oracle" and s != candidate]
    by: OrderedDict[tuple, OrderedDict[str, dict]] = OrderedDict()
    for r in rows:
        if r["law"] == BASELINE:
            continue
        by.setdefault((r["law"], r["weighting"]), OrderedDict()).setdefault(r["maneuver"], {})[
            r["supervisor"]
        ] = r
    kinds = [k for k in ("fixed", "fuzzy") if any(types[s] == k for s in types if s != candidate)]
    if any(
        types[s] not in ("fixed", "fuzzy")
        for s in types
        if s not in (candidate, BASELINE, *oracles)
    ):
        kinds.append("other")
    groups, text = [], []
    for (law, w), mans in by.items():
        out_rows = []
        for man, sups in mans.items():
            if candidate not in sups:
                continue
            c = sups[candidate]
            limit = speed_limit_deg_s or limits[c["group"]]
            best = {}
            for kind in kinds:
                cands = [
                    (r["Ef_integral"], s)
                    for s, r in sups.items()
                    if s != candidate
                    and s not in oracles
                    and (types[s] if types[s] in ("fixed", "fuzzy") else "other") == kind
                    and _qualified(r, limit)
                ]
                best[kind] = min(cands) if cands else (math.nan, None)
            other = min((e for e, s in best.values() if s is not None), default=math.nan)
            ok = _qualified(c, limit)
            ratio = c["Ef_integral"] / other if ok and math.isfinite(other) else math.nan
            orc = sups.get(oracles[0]) if oracles else None
            orc_e = orc["Ef_integral"] if orc is not None and _qualified(orc, limit) else math.nan
            share = (
                (other - c["Ef_integral"]) / (other - orc_e)
                if ok and math.isfinite(other) and math.isfinite(orc_e) and other > orc_e
                else math.nan
            )
            out_rows.append(
                {
                    "maneuver": man,
                    "candidate": c,
                    "qualified": ok,
                    "best": best,
                    "best_other": other,
                    "ratio": ratio,
                    "oracle": orc_e,
                    "oracle_share": share,
                    "win": ok and (not math.isfinite(other) or c["Ef_integral"] < other),
                }
            )
        rnd = [o for o in out_rows if o["maneuver"].startswith(RANDOM_PREFIX)]
        summary: dict[str, Any] = {}
        if rnd:
            names = [o["maneuver"] for o in rnd]
            sums = {}
            for s in types:
                if s == BASELINE:
                    continue
                runs = [mans[n].get(s) for n in names]
                if all(r is not None for r in runs):
                    lim = speed_limit_deg_s or limits[runs[0]["group"]]
                    if all(_qualified(r, lim) for r in runs):
                        sums[s] = sum(r["Ef_integral"] for r in runs)
            others = {s: v for s, v in sums.items() if s != candidate and s not in oracles}
            best_sum = min(others.items(), key=lambda kv: kv[1]) if others else (None, math.nan)
            summary = {
                "n": len(rnd),
                "wins": sum(o["win"] for o in rnd),
                "candidate_qualified_on_all": candidate in sums,
                "sums": dict(sorted(sums.items(), key=lambda kv: kv[1])),
                "best_other_sum": best_sum,
                "sum_ratio": (
                    sums[candidate] / best_sum[1] if candidate in sums and best_sum[0] else math.nan
                ),
            }
        with_share = [o for o in out_rows if math.isfinite(o["oracle_share"])]
        shares = [o["oracle_share"] for o in with_share]
        gained = sum(o["best_other"] - o["candidate"]["Ef_integral"] for o in with_share)
        possible = sum(o["best_other"] - o["oracle"] for o in with_share)
        ratios = [o["ratio"] for o in out_rows if math.isfinite(o["ratio"])]
        overall = {
            "n": len(out_rows),
            "wins": sum(o["win"] for o in out_rows),
            "qualified": sum(o["qualified"] for o in out_rows),
            "mean_ratio": sum(ratios) / len(ratios) if ratios else math.nan,
            "mean_oracle_share": sum(shares) / len(shares) if shares else math.nan,
            "median_oracle_share": statistics.median(shares) if shares else math.nan,
            "aggregate_oracle_share": gained / possible if shares else math.nan,
            "oracle": oracles[0] if oracles else None,
        }
        groups.append(
            {"law": law, "weighting": w, "rows": out_rows, "random": summary, "all": overall}
        )
        text.append(_markdown(candidate, law, w, out_rows, kinds, summary, overall))
    return {"markdown": "\n\n".join(text), "groups": groups}


def _cell(best: tuple[float, str | None]) -> str:
    e, s = best
    return "none qualified" if s is None else f"{fmt(e)} ({s})"


def _markdown(
    candidate: str,
    law: str,
    w: str,
    rows: list[dict],
    kinds: list[str],
    summary: Mapping[str, Any],
    overall: Mapping[str, Any],
) -> str:
    orc = overall["oracle"]
    headers = [
        "maneuver",
        f"{candidate}: Ef_integral J·s (peak °/s)",
        *(f"best qualified {k}" for k in kinds),
        f"{candidate} / best",
        "result",
        *([f"{orc} (not causal)", "oracle share"] if orc else []),
    ]
    body = []
    for o in rows:
        c = o["candidate"]
        body.append(
            [
                o["maneuver"],
                f"{fmt(c['Ef_integral'])} ({c['peak_speed']:.0f}{'' if o['qualified'] else ', not qualified'})",
                *(_cell(o["best"][k]) for k in kinds),
                fmt(o["ratio"], 3),
                "win" if o["win"] else "LOSS",
                *([fmt(o["oracle"]), fmt(o["oracle_share"], 3)] if orc else []),
            ]
        )
    right = [False] + [True] * (2 + len(kinds)) + [False] + [True] * (2 if orc else 0)
    out = [
        f"Goal check of {candidate!r} ({law}, {w}): lower Ef_integral than every qualified "
        "competitor (stable, peak joint speed under the limit)",
        "",
        markdown_table(headers, body, right),
        "",
        f"All {overall['n']} maneuvers: {candidate} wins on {overall['wins']} "
        f"({100 * overall['wins'] / max(overall['n'], 1):.0f} %), qualified on "
        f"{overall['qualified']}; mean {candidate} / best {fmt(overall['mean_ratio'], 3)}"
        + (
            f"; mean oracle share {fmt(overall['mean_oracle_share'], 3)} (median "
            f"{fmt(overall['median_oracle_share'], 3)}; aggregate Σ(best − {candidate}) / "
            f"Σ(best − oracle) {fmt(overall['aggregate_oracle_share'], 3)})"
            if orc
            else ""
        ),
    ]
    if summary:
        sums = ", ".join(f"{s} {fmt(v)}" for s, v in summary["sums"].items())
        name, best = summary["best_other_sum"]
        out += [
            "",
            f"Random set ({summary['n']} maneuvers): {candidate} wins on "
            f"{summary['wins']} of {summary['n']}; qualified on every one: "
            f"{'yes' if summary['candidate_qualified_on_all'] else 'no'}; sum of Ef_integral "
            f"(supervisors qualified on every maneuver): {sums or 'none'}; {candidate} / best "
            f"other sum ({name}): {fmt(summary['sum_ratio'], 3)}",
        ]
    return "\n".join(out)
