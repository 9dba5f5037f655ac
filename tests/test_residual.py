"""The residual-fuzzy supervisor (a learned correction on a thesis fuzzy case) and its CMA-ES
trainer (``algo: residual_es``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from flexbase.configs import CONFIG_DIR
from flexbase.evaluate.supervisor_spec import resolve_supervisor
from flexbase.supervisors import FuzzySupervisor
from flexbase.supervisors.registry import make_supervisor
from flexbase.supervisors.residual import N_FEATURES, ResidualFuzzy
from flexbase.train.cli import main as train_main
from flexbase.train.config import load_config, validate_config
from flexbase.train.residual_es import score

from flexbase_env import observation as O
from flexbase_env.config import ConfigError, write_yaml


def _obs(n=200, seed=0):
    rng = np.random.default_rng(seed)
    o = rng.normal(0.0, 1.0, (n, O.OBS_DIM))
    o[:, O.BASE_ENERGY] = np.abs(o[:, O.BASE_ENERGY])
    o[:, O.THETAD] *= 1.5  # rad/s, around the 135 °/s = 2.36 rad/s limit
    o[:, O.GAMMA_PREV] = rng.uniform(0, 1, n)
    return o


def _policy(w=None, c=0.0, case="case1", scale=1.0):
    rng = np.random.default_rng(1)
    w = np.zeros(N_FEATURES) if w is None else w
    return ResidualFuzzy(
        case, w, c, rng.normal(0, 1, N_FEATURES), rng.uniform(0.5, 2, N_FEATURES), scale=scale
    )


def test_zero_correction_is_the_fuzzy_case():
    obs = _obs()
    for case in ("case1", "case2", "case3", "case4"):
        ref = FuzzySupervisor.from_case(case).predict(obs)[0]
        got = _policy(case=case).predict(obs)[0]
        np.testing.assert_array_equal(got, np.clip(ref, 1e-5, 1.0))


def test_correction_is_bounded_by_scale_and_finite_on_bad_input():
    obs = _obs()
    rng = np.random.default_rng(2)
    pol = _policy(w=rng.normal(0, 5, N_FEATURES), c=0.3, scale=0.5)
    base = FuzzySupervisor.from_case("case1").predict(obs)[0].astype(np.float64).reshape(-1)
    g = pol.predict(obs)[0].astype(np.float64).reshape(-1)
    inside = (base > 1e-3) & (base < 0.3)  # away from the clip bounds
    ratio = np.log10(g[inside] / base[inside])
    assert inside.sum() > 20
    assert np.all(np.abs(ratio) <= 0.5 + 1e-6) and np.ptp(ratio) > 0.1  # varies, bounded
    bad = obs[:3].copy()
    bad[0, 4] = np.nan
    bad[1, O.BASE_ENERGY] = np.inf
    bad[2, :] = 0.0
    out = pol.predict(bad)[0]
    assert np.isfinite(out).all() and (out >= 0).all() and (out <= 1).all()


def test_policy_file_roundtrip_and_errors(tmp_path):
    rng = np.random.default_rng(3)
    pol = _policy(w=rng.normal(0, 1, N_FEATURES), c=-0.2, case="case4")
    path = pol.save(tmp_path / "run" / "policy.json")
    back = ResidualFuzzy.from_file(tmp_path / "run")
    obs = _obs()
    np.testing.assert_array_equal(back.predict(obs)[0], pol.predict(obs)[0])
    data = json.loads(path.read_text())
    data["weights"] = data["weights"][:-1]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"bad\.json: weights: expected 21"):
        ResidualFuzzy.from_file(bad)
    (tmp_path / "junk.json").write_text("{")
    with pytest.raises(ValueError, match="junk.json"):
        ResidualFuzzy.from_file(tmp_path / "junk.json")
    with pytest.raises(ValueError, match="base_case"):
        ResidualFuzzy("case9", np.zeros(N_FEATURES), 0.0, np.zeros(N_FEATURES), np.ones(21))


def test_registry_and_harness_spec(tmp_path):
    pol = _policy(c=0.1)
    pol.save(tmp_path / "run" / "policy.json")
    a = make_supervisor({"type": "residual", "path": str(tmp_path / "run")})
    b = make_supervisor(str(tmp_path / "run"))  # a run directory spec
    obs = _obs()
    np.testing.assert_array_equal(a.predict(obs)[0], pol.predict(obs)[0])
    np.testing.assert_array_equal(b.predict(obs)[0], pol.predict(obs)[0])
    resolved = resolve_supervisor(str(tmp_path / "run"))
    assert resolved.config["type"] == "residual"
    assert list(resolved.files) == [str(tmp_path / "run" / "policy.json")]
    with pytest.raises(ConfigError, match="prefer_best"):
        make_supervisor(
            {"type": "residual", "path": str(tmp_path / "run/policy.json"), "prefer_best": True}
        )


def test_score_ranks_wins_losses_and_violations():
    es = {"hinge": 2.0, "margin": 0.02, "speed_margin": 0.97}
    best = np.array([10.0, 10.0, 10.0, 10.0])
    ef = np.array([9.0, 11.0, 1.0, 1.0])
    peak = np.array([100.0, 100.0, 134.0, 100.0])  # 134 > 0.97 * 135: a violation
    bad = np.array([False, False, False, True])
    s = score(ef, peak, bad, best, es, limit=135.0)
    assert s[0] == pytest.approx(np.log(0.9))  # a clear win: no hinge
    assert s[1] == pytest.approx(np.log(1.1) + 2.0 * (np.log(1.1) + 0.02))
    assert s[2] > 1.0 and s[3] == pytest.approx(1.0)  # violations cost more than any loss here
    assert s[0] < 0 < s[1] < s[3] < s[2]


TINY = {
    "algo": "residual_es",
    "residual_es": {"n_random": 2, "popsize": 4, "generations": 3, "eval_every": 2},
    "eval": {"n_random": 1, "seed": 1000},
    "seed": 5,
}


def _train(tmp_path, out, *extra, cfg=TINY):
    path = tmp_path / "cfg.yaml"
    write_yaml(path, cfg)
    return train_main(["--config", str(path), "--out", str(out), "--no-progress", *extra])


def test_training_writes_the_run_and_resume_continues_exactly(tmp_path):
    assert _train(tmp_path, tmp_path / "full") == 0
    full = tmp_path / "full"
    rows = (full / "progress.csv").read_text().splitlines()
    assert len(rows) == 4 and rows[0].startswith("generation,")
    assert rows[2].split(",")[4] != ""  # validation at generation 2
    final = ResidualFuzzy.from_file(full)
    best = ResidualFuzzy.from_file(full / "best")
    assert final.base_case == best.base_case
    # two generations, then resume to three: the same policy as the uninterrupted run
    short = {**TINY, "residual_es": {**TINY["residual_es"], "generations": 2}}
    assert _train(tmp_path, tmp_path / "part", cfg=short) == 0
    assert (
        _train(tmp_path, tmp_path / "part", "--resume", str(tmp_path / "part/checkpoint.pkl")) == 0
    )
    resumed = ResidualFuzzy.from_file(tmp_path / "part")
    np.testing.assert_array_equal(resumed.w, final.w)
    assert resumed.c == final.c
    assert len((tmp_path / "part" / "progress.csv").read_text().splitlines()) == 4
    assert _train(tmp_path, full) == 2  # a finished run is not overwritten silently


def test_config_checks():
    cfg = validate_config(TINY)
    assert cfg["residual_es"]["base_case"] == "auto"
    with pytest.raises(ConfigError, match="residual_es.popsize"):
        validate_config({**TINY, "residual_es": {"popsize": 1}})
    assert load_config(CONFIG_DIR / "train" / "residual_es.yaml")["algo"] == "residual_es"


def test_the_test_seed_is_refused(tmp_path):
    cfg = {**TINY, "residual_es": {**TINY["residual_es"], "train_seed": 2026}}
    assert _train(tmp_path, tmp_path / "x", cfg=cfg) == 2


def test_shipped_residual_policy_runs_stable_under_the_limit_and_beats_its_base_on_t():
    """The packaged policy (registry name ``residual``) on T: stable, under 135 °/s, and lower
    base energy than the fuzzy case it corrects (what it was trained for)."""
    from flexbase_env.metrics import episode_metrics
    from flexbase_env.rollout import rollout_batch

    sup = make_supervisor("residual")
    assert isinstance(sup, ResidualFuzzy)
    base = FuzzySupervisor.from_case(sup.base_case)
    rec_sup, rec_base = (
        episode_metrics(r)
        for r in (rollout_batch(sup, 1, maneuver="T")[0], rollout_batch(base, 1, maneuver="T")[0])
    )
    assert not rec_sup.unstable and rec_sup.peak_speed < 135.0
    assert rec_sup.Ef_integral < rec_base.Ef_integral
