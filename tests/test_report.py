"""Reports cannot mislead: an unstable run is never counted as a reduction."""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest
from flexbase.evaluate.report import NORM_KEYS, aggregate_markdown, metric_rows, random_aggregate
from flexbase.supervisors.fixed import FixedGamma

import flexbase_env  # noqa: F401
from flexbase_env.metrics import EpisodeMetrics, episode_metrics
from flexbase_env.rollout import rollout


def _metrics(Ef_integral, unstable=False, peak=100.0):
    return EpisodeMetrics(
        e=0.01,
        CE=10.0,
        CE_episode=8.0,
        peak_speed=peak,
        Ef_peak=1.0,
        Ef_final=1.0,
        Ef_integral=Ef_integral,
        Ef_mean=1.0,
        unstable=unstable,
        t_unstable=0.45 if unstable else math.nan,
        termination_reason="joint_speed_limit" if unstable else "",
        n_steps=45 if unstable else 600,
    )


def _result(man, sup, m, law="rw_de"):
    return {
        "key": f"{man}-{sup}",
        "metrics": dataclasses.asdict(m),
        "spec": {
            "group": man,
            "law": law,
            "maneuver": {"name": man},
            "weighting": "W1",
            "supervisor": sup,
            "supervisor_config": {"type": "fixed", "gamma": 0.05},
        },
    }


def test_unstable_runs_have_no_normalised_figures_and_leave_the_aggregate():
    res = []
    for i in range(4):
        man = f"random_{i + 1:02d}"
        res.append(_result(man, "baseline", _metrics(10.0), law="baseline"))
        # supervisor A: completes every run at 0.9 of the baseline energy
        res.append(_result(man, "A", _metrics(9.0)))
        # supervisor B: unstable on 3 of 4 (truncated energy 0.01 of the baseline), 0.95 on one
        res.append(_result(man, "B", _metrics(0.1 if i < 3 else 9.5, unstable=i < 3, peak=400.0)))
    rows = metric_rows(res)
    for r in rows:
        if r["unstable"]:
            assert all(r[k] is None for k in NORM_KEYS)
            assert r["Ef_integral"] == pytest.approx(0.1)  # the raw figure is kept
        else:
            assert r["Ef_integral_norm"] is not None
    agg = {a["supervisor"]: a for a in random_aggregate(rows)}
    assert agg["A"]["stable"] == "4/4" and agg["B"]["stable"] == "1/4"
    assert agg["A"]["mean_Ef_integral_norm"] == pytest.approx(0.9)
    assert agg["B"]["mean_Ef_integral_norm"] == pytest.approx(
        0.95
    )  # not 0.26 (with truncated runs)
    assert agg["B"]["max_peak_speed"] == pytest.approx(400.0)
    assert "1/4" in aggregate_markdown(list(agg.values()))


def test_all_unstable_aggregate_is_nan():
    res = [
        _result("random_01", "baseline", _metrics(10.0), law="baseline"),
        _result("random_01", "B", _metrics(0.1, unstable=True)),
    ]
    (a,) = [x for x in random_aggregate(metric_rows(res)) if x["supervisor"] == "B"]
    assert a["stable"] == "0/1" and math.isnan(a["mean_Ef_integral_norm"])


def test_rollout_control_effort_covers_the_maneuver_only():
    """CE of a rollout = mean τᵀτ of the T_m/dt steps of the maneuver (eq. 125); v0 (one control
    period per step), where τ of the step is the τ of its only control period."""
    env = gym.make("FlexBase-v0", maneuver="T", law="gpm")
    rec = rollout(env, FixedGamma(0.5))
    m = episode_metrics(rec)
    tau = np.asarray(rec.tau)
    n_man = int(round(3.0 / 0.01))
    assert len(tau) == 2 * n_man
    assert m.CE == pytest.approx(np.mean(np.sum(tau[:n_man] ** 2, axis=1)), rel=1e-12)
    assert m.CE_episode == pytest.approx(np.mean(np.sum(tau**2, axis=1)), rel=1e-12)
    assert m.CE != pytest.approx(m.CE_episode, rel=1e-3)
