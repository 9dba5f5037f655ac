"""The oracle (supervisors/oracle.py): its batched episode kernel against the env, the
never-worse-than-fixed-γ property, the speed constraint, the cache."""

from __future__ import annotations

import json

import numpy as np
import pytest
from flexbase.supervisors import make_supervisor
from flexbase.supervisors.oracle import OracleProblem, OracleSettings, OracleSupervisor, solve

import flexbase_env  # noqa: F401
from flexbase_env.env import FlexBaseEnv
from flexbase_env.metrics import episode_metrics
from flexbase_env.params import D_EF, N_DIAG
from flexbase_env.rollout import rollout
from flexbase_env.schedule import evaluate_schedules
from flexbase_env.simulator import OK, run_episode

SMALL = OracleSettings(segments=4, budget=48, popsize=8, seed=0)
THESIS_GAMMAS = (1e-5, 1e-3, 1e-2, 5e-2, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)


def test_schedule_kernel_matches_env_rollout():
    """A γ sequence run by the batched kernel gives the harness' Ef_integral and peak speed of
    the same sequence played step by step through the env."""
    env = FlexBaseEnv(maneuver="Y")
    env.reset()
    rng = np.random.default_rng(3)
    gam = 10 ** rng.uniform(-1.5, 0, env.n_steps)
    r = evaluate_schedules(
        env.prm, env._x.copy(), np.stack([gam, np.ones(env.n_steps)]), np.deg2rad(360.0), 1e-3
    )

    class Seq:
        k = 0

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            g = gam[self.k]
            self.k += 1
            return np.array([g], np.float32), state

    m = episode_metrics(rollout(env, Seq()))
    assert r["status"][0] == OK and not m.unstable
    # the env casts γ to float32 on the way in: agreement to float32 precision of γ
    assert r["Ef_integral"][0] == pytest.approx(m.Ef_integral, rel=1e-5)
    assert np.rad2deg(r["peak_speed"][0]) == pytest.approx(m.peak_speed, rel=1e-5)


def _fixed_runs(problem):
    """(Ef_integral, qualified) of every thesis fixed γ by the fixed-γ episode loop."""
    out = []
    for g in THESIS_GAMMAS:
        x = problem.x0.copy()
        hist = np.zeros((problem.n_steps, N_DIAG))
        k, st = run_episode(
            problem.prm, x, problem.n_steps, g, problem.hard_limit, problem.sigma_tol, hist
        )
        thd = np.max(np.abs(hist[:k, 19]))  # D_THD_PEAK
        ok = st == OK and k == problem.n_steps and thd <= problem.speed_limit
        out.append((float(np.sum(hist[:k, D_EF]) * problem.dt), ok))
    return out


@pytest.mark.parametrize("limit", [135.0, 60.0])
def test_oracle_never_worse_than_fixed_and_under_limit(limit, tmp_path):
    cfg = {"joint_speed_limit_deg_s": limit}
    problem = OracleProblem("T", cfg, settings=SMALL)
    res = solve(problem, tmp_path)
    assert res["feasible"]
    qualified = [e for e, ok in _fixed_runs(problem) if ok]
    assert qualified, "γ = 1 is expected to qualify"
    assert res["Ef_integral"] <= min(qualified) * (1 + 1e-12)
    assert res["Ef_integral"] <= res["best_fixed"]["Ef_integral"] * (1 + 1e-12)
    # played through the env by the supervisor: the same figures, stable, under the limit
    sup = OracleSupervisor(SMALL, tmp_path)
    env = FlexBaseEnv(maneuver="T", config=cfg)
    m = episode_metrics(rollout(env, sup))
    assert not m.unstable and m.peak_speed <= limit
    assert m.Ef_integral == pytest.approx(res["Ef_integral"], rel=1e-5)
    assert sup.result["cached"]


def test_cache_reuse_and_key(tmp_path, monkeypatch):
    import flexbase.supervisors.oracle as oracle

    p = OracleProblem("Y", settings=SMALL)
    first = solve(p, tmp_path)
    assert not first["cached"]
    files = list(tmp_path.iterdir())
    assert [f.name for f in files] == [f"{p.key()}.json"]  # no temporary file left behind
    assert json.loads(files[0].read_text())["Ef_integral"] == first["Ef_integral"]

    def boom(problem):
        raise AssertionError("optimise called despite a cached result")

    monkeypatch.setattr(oracle, "optimise", boom)
    again = solve(OracleProblem("Y", settings=SMALL), tmp_path)
    assert again["cached"] and again["log10_gamma"] == first["log10_gamma"]
    # the key is the maneuver's physics, not its name; configs and settings change it
    named = OracleProblem({**_y_mapping(), "name": "other"}, settings=SMALL)
    assert named.key() == p.key()
    assert OracleProblem("Y", {"dt": 0.005}, settings=SMALL).key() != p.key()
    assert OracleProblem("Y", settings=OracleSettings(segments=5, budget=48)).key() != p.key()
    with pytest.raises(AssertionError, match="despite"):
        solve(OracleProblem("Y", {"dt": 0.005}, settings=SMALL), tmp_path)


def _y_mapping():
    from flexbase_env.config import to_dict
    from flexbase_env.maneuver import resolve_maneuver

    return to_dict(resolve_maneuver("Y"))


def test_oracle_is_not_causal_and_needs_the_maneuver(tmp_path):
    sup = make_supervisor(
        {"type": "oracle", "segments": 3, "budget": 0, "cache_dir": str(tmp_path)}
    )
    assert isinstance(sup, OracleSupervisor) and sup.causal is False
    with pytest.raises(RuntimeError, match="needs the maneuver"):
        sup.predict(np.zeros(19, np.float32))
    with pytest.raises(ValueError, match="segments"):
        OracleSettings(segments=0)
