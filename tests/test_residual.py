"""The residual-fuzzy supervisor (a learned correction on a thesis fuzzy case) and its CMA-ES
trainer (``algo: residual_es``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from flexbase.configs import CONFIG_DIR
from flexbase.evaluate.supervisor_spec import resolve_supervisor
from flexbase.supervisors import FuzzySupervisor
from flexbase.supervisors.registry import make_supervisor
from flexbase.supervisors.residual import (
    FEATURE_SETS,
    FORMAT_V1,
    MIXTURE_FIXED,
    N_FEATURES,
    FeatureState,
    ResidualFuzzy,
    features,
    n_params,
)
from flexbase.train.cli import main as train_main
from flexbase.train.config import load_config, validate_config
from flexbase.train.residual_es import _Problem, optimizer, score

from flexbase_env import observation as O
from flexbase_env.config import ConfigError, ManeuverConfig, write_yaml
from flexbase_env.vector import FlexBaseVectorEnv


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
        case,
        np.append(w, c),
        rng.normal(0, 1, N_FEATURES),
        rng.uniform(0.5, 2, N_FEATURES),
        scale=scale,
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
    data["params"] = data["params"][:-1]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"bad\.json: params: expected 22"):
        ResidualFuzzy.from_file(bad)
    (tmp_path / "junk.json").write_text("{")
    with pytest.raises(ValueError, match="junk.json"):
        ResidualFuzzy.from_file(tmp_path / "junk.json")
    with pytest.raises(ValueError, match="base_case"):
        ResidualFuzzy("case9", np.zeros(N_FEATURES + 1), np.zeros(N_FEATURES), np.ones(21))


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


def test_win_weight_counts_near_misses_more_than_hopeless_losses():
    es = {"hinge": 2.0, "margin": 0.02, "speed_margin": 0.97}
    best = np.full(5, 10.0)
    ef = 10.0 * np.exp([-0.5, -0.02, 0.0, 0.5, 0.0])  # a clear win, at the margin, ..., a loss
    peak = np.array([100.0, 100.0, 100.0, 100.0, 134.0])  # the last: a violation
    bad = np.zeros(5, bool)
    plain = score(ef, peak, bad, best, es, limit=135.0)
    np.testing.assert_array_equal(
        plain, score(ef, peak, bad, best, {**es, "win_weight": 0.0}, 135.0)
    )
    w = {**es, "win_weight": 0.5, "win_width": 0.02}
    extra = score(ef, peak, bad, best, w, limit=135.0) - plain
    assert extra[0] == pytest.approx(0.0, abs=1e-9)  # a clear win: nothing added
    assert extra[1] == pytest.approx(0.25)  # at lr = -margin: half the weight
    assert extra[2] == pytest.approx(0.5 / (1.0 + np.exp(-1.0)))
    assert extra[3] == pytest.approx(0.5) and extra[4] == pytest.approx(0.5)  # a loss: all of it
    # the smoothed count saturates: a step of 0.01 in log ratio moves a near miss (slope
    # w / (4 width) = 6.25 at the margin) and not a hopeless loss
    moved = score(ef * np.exp(0.01), peak, bad, best, w, 135.0)
    gain = (moved - score(ef * np.exp(0.01), peak, bad, best, es, 135.0)) - extra
    assert gain[1] == pytest.approx(0.5 * (1.0 / (1.0 + np.exp(-0.5)) - 0.5))
    assert 0.06 < gain[1] and abs(gain[3]) < 1e-9


TINY = {
    "algo": "residual_es",
    "residual_es": {
        "n_random": 2,
        "popsize": 4,
        "generations": 3,
        "eval_every": 2,
        "feature_set": "stateful",
        "hidden": 2,
        "base": "mixture",
        "gate_features": "summary",
    },
    "eval": {"n_random": 1, "seed": 1000},
    "seed": 5,
}


def _train(tmp_path, out, *extra, cfg=TINY):
    path = tmp_path / "cfg.yaml"
    write_yaml(path, cfg)
    return train_main(["--config", str(path), "--out", str(out), "--no-progress", *extra])


def test_training_writes_the_run_and_resume_continues_exactly(tmp_path, capsys):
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
    arch = (final.feature_set, final.hidden, final.base_kind, final.gate_features)
    assert arch == ("stateful", 2, "mixture", "summary")
    np.testing.assert_array_equal(resumed.params, final.params)
    assert len((tmp_path / "part" / "progress.csv").read_text().splitlines()) == 4
    # the env-step count: cumulative, the same after a resume, and in the run's meta
    for run in ("full", "part"):
        rows = (tmp_path / run / "progress.csv").read_text().splitlines()
        assert rows[0].endswith(",env_steps")
        steps = [int(r.split(",")[-1]) for r in rows[1:]]
        # 4 candidates x 4 training maneuvers (T, Y + 2 random) of >= 250 steps each
        assert steps[0] >= 16 * 250 and np.all(np.diff(steps) > 0)
        assert (
            yaml.safe_load((tmp_path / run / "config.yaml").read_text())["meta"]["env_steps"]
            == steps[-1]
        )
        if run == "full":
            want = steps
    assert steps == want
    assert _train(tmp_path, full) == 2  # a finished run is not overwritten silently
    # a checkpoint continues only with its architecture
    other = {**TINY, "residual_es": {**TINY["residual_es"], "gate_features": "all"}}
    ckpt = str(tmp_path / "part/checkpoint.pkl")
    assert _train(tmp_path, tmp_path / "part", "--resume", ckpt, cfg=other) == 2
    assert "residual_es.gate_features = 'summary'" in capsys.readouterr().err


def test_gate_sigma_widens_only_the_gate_block():
    es = validate_config(TINY)["residual_es"]
    nf = FEATURE_SETS["stateful"]
    nc = n_params(nf, es["hidden"])  # the correction's parameters come first
    base = np.asarray(optimizer(nf, {**es, "popsize": 400}, 0).ask())
    wide = np.asarray(optimizer(nf, {**es, "popsize": 400, "gate_sigma": 5.0}, 0).ask())
    assert base.shape[1] == wide.shape[1] == n_params(nf, 2, "mixture", "summary")
    for Z in (base, wide):
        assert Z[:, :nc].std() == pytest.approx(es["sigma0"], rel=0.05)
    assert base[:, nc:].std() == pytest.approx(es["sigma0"], rel=0.05)
    assert wide[:, nc:].std() == pytest.approx(5.0 * es["sigma0"], rel=0.05)
    with pytest.raises(ConfigError, match=r"residual_es.gate_sigma"):
        validate_config({**TINY, "residual_es": {"gate_sigma": 0.0}})


def test_config_checks():
    cfg = validate_config(TINY)
    assert cfg["residual_es"]["base_case"] == "auto"
    with pytest.raises(ConfigError, match="residual_es.popsize"):
        validate_config({**TINY, "residual_es": {"popsize": 1}})
    with pytest.raises(ConfigError, match=r"residual_es.hidden.*\[0, 64\]"):
        validate_config({**TINY, "residual_es": {"hidden": 65}})
    with pytest.raises(ConfigError, match=r"residual_es.win_width"):
        validate_config({**TINY, "residual_es": {"win_width": 0.0}})
    with pytest.raises(ConfigError, match=r"residual_es.win_weight"):
        validate_config({**TINY, "residual_es": {"win_weight": -1.0}})
    with pytest.raises(ConfigError, match="residual_es.feature_set.*stateful"):
        validate_config({**TINY, "residual_es": {"feature_set": "future"}})
    assert load_config(CONFIG_DIR / "train" / "residual_es.yaml")["algo"] == "residual_es"
    old = load_config(CONFIG_DIR / "train" / "residual_es_v1.yaml")["residual_es"]
    assert (old["base"], old["feature_set"], old["hidden"]) == ("case", "current", 0)


def test_the_test_seed_is_refused(tmp_path):
    cfg = {**TINY, "residual_es": {**TINY["residual_es"], "train_seed": 2026}}
    assert _train(tmp_path, tmp_path / "x", cfg=cfg) == 2


def test_shipped_residual_policy_runs_stable_under_the_limit_and_beats_its_base_on_t():
    """The packaged policy (registry name ``residual``) on T: stable, under 135 °/s, and lower
    base energy than the fuzzy case of its record (``base_case``, the automatic choice: the
    best fuzzy case on the training set)."""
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


# --- format /2: the stateful features and the hidden layer ------------------------------------


def _stateful_policy(hidden=3, seed=4, scale=1.0, base="case", gate="all"):
    rng = np.random.default_rng(seed)
    nf = FEATURE_SETS["stateful"]
    return ResidualFuzzy(
        "case1",
        rng.normal(0, 0.5, n_params(nf, hidden, base, gate)),
        rng.normal(0, 1, nf),
        rng.uniform(0.5, 2, nf),
        feature_set="stateful",
        hidden=hidden,
        base=base,
        gate_features=gate,
        scale=scale,
    )


def _episode(pol, obs_seq, starts=None):
    """γ of ``pol`` along a sequence of observation batches (one predict per step)."""
    out = []
    for k, o in enumerate(obs_seq):
        start = (k == 0) if starts is None else starts[k]
        out.append(pol.predict(o, episode_start=np.full(o.shape[0], start))[0].reshape(-1))
    return np.array(out)


def test_stateful_features_are_causal_and_reset_by_episode_start():
    pol = _stateful_policy()
    seq = [_obs(n=4, seed=s) for s in range(30)]
    ref = _episode(pol, seq)
    later = [o.copy() for o in seq]
    for o in later[12:]:  # change only the future of step 11
        o[:, O.BASE_ENERGY] *= 50.0
        o[:, O.XDD_CMD] *= 20.0
        o[:, O.SPEED_RATIO] *= 3.0
    got = _episode(pol, later)
    np.testing.assert_array_equal(got[:12], ref[:12])  # the past does not see the future
    assert np.abs(got[12:] - ref[12:]).max() > 1e-3  # ... and the features do matter
    # the running state matters: the same observation gives another γ later in the episode
    same = [seq[0]] * 8
    g = _episode(pol, same)
    assert np.abs(g[-1] - g[0]).max() > 1e-4
    # episode_start resets the state of the flagged envs only
    starts = [True] + [False] * 29
    pol2 = _stateful_policy()
    _episode(pol2, seq, starts)
    again = pol2.predict(seq[0], episode_start=np.array([True, False, True, False]))[0].reshape(-1)
    assert again[0] == ref[0, 0] and again[2] == ref[0, 2]
    assert again[1] != ref[0, 1]  # env 1 kept its episode's state
    np.testing.assert_array_equal(pol2._state.step, [1, 31, 1, 31])
    pol2.reset()
    np.testing.assert_array_equal(_episode(pol2, seq), ref)  # reset(): a fresh episode


def test_scale_features_extend_stateful_and_are_causal():
    seq = [_obs(n=4, seed=s) for s in range(12)]
    st, sc = FeatureState(4), FeatureState(4)
    for k, o in enumerate(seq):
        a, b = features(o, st, "stateful"), features(o, sc, "scale")
        assert b.shape == (4, FEATURE_SETS["scale"]) == (4, FEATURE_SETS["stateful"] + 4)
        np.testing.assert_array_equal(b[:, : a.shape[1]], a)  # stateful unchanged
        lp = np.log10(np.linalg.norm(o[:, O.P], axis=1))
        lpd = np.log10(np.linalg.norm(o[:, O.PD], axis=1))
        np.testing.assert_allclose(b[:, -4:-2], np.c_[lp, lpd], rtol=1e-12)
        if k == 0:
            first = b[:, -4:-2].copy()
            running = first
        running = np.maximum(running, b[:, -4:-2])
        np.testing.assert_allclose(b[:, -2:], running, rtol=1e-12)  # running maxima
    # at rest (p = ṗ = 0) the logs sit at the floor, finite
    zero = _obs(n=2)
    zero[:, O.P] = 0.0
    zero[:, O.PD] = 0.0
    assert np.isfinite(features(zero, FeatureState(2), "scale")).all()
    pol = ResidualFuzzy(
        "case1",
        np.random.default_rng(0).normal(0, 0.5, n_params(FEATURE_SETS["scale"], 0, "mixture")),
        np.zeros(FEATURE_SETS["scale"]),
        np.ones(FEATURE_SETS["scale"]),
        feature_set="scale",
        base="mixture",
    )
    assert pol.stateful
    ref = _episode(pol, seq)
    later = [o.copy() for o in seq]
    for o in later[6:]:
        o[:, O.PD] *= 100.0
    got = _episode(pol, later)
    np.testing.assert_array_equal(got[:6], ref[:6])
    assert np.abs(got[6:] - ref[6:]).max() > 1e-3


def test_scale_features_tell_a_light_payload_from_a_heavy_one():
    """The same command with payloads from 3 kg to 1 t: within 0.1 s the base's response,
    log10 ‖p‖ and log10 ‖ṗ‖ (current and running max), grows with the payload, by more than half
    a decade from 3 kg to 1 t (the robot's own links move the base too)."""
    masses = (3.0, 100.0, 300.0, 1000.0)
    mans = [ManeuverConfig(name=f"m{m:g}", payload_mass=m, d_m=(0.5, 0.3), T_m=3.0) for m in masses]
    envs = FlexBaseVectorEnv(len(masses), autoreset_mode="Disabled", maneuver=mans, law="rw_de")
    obs, _ = envs.reset(seed=0)
    state = FeatureState(len(masses))
    for _ in range(10):
        phi = features(obs, state, "scale")
        obs, *_ = envs.step(np.full((len(masses), 1), 1e-2, np.float32))
    envs.close()
    scale = phi[:, -4:]
    assert (np.diff(scale, axis=0) > 0.1).all()  # each column rises with the payload
    assert (scale[-1] - scale[0] > 0.5).all()


@pytest.mark.parametrize(
    ("base", "gate"), [("case", "all"), ("mixture", "all"), ("mixture", "summary")]
)
def test_hidden_layer_and_base_are_the_documented_formula(base, gate):
    """γ = clip(γ_base · 10^(s tanh(wᵀφ + c + vᵀ tanh(Aφ + b)))), written out per env; the
    mixture base log10 γ_base = Σ softmax(Bφ_g + β)_k log10 max(γ_k, γ_min), φ_g = φ (gate
    ``all``) or its entries after the observation's (``summary``)."""
    pol = _stateful_policy(hidden=3, scale=0.7, base=base, gate=gate)
    seq = [_obs(n=5, seed=s) for s in range(3)]
    g = _episode(pol, seq)
    nf, h = FEATURE_SETS["stateful"], 3
    z = pol.params
    w, c = z[:nf], z[nf]
    A = z[nf + 1 : nf + 1 + h * nf].reshape(h, nf)
    end = nf + 1 + h * (nf + 2)
    b, v = z[nf + 1 + h * nf : nf + 1 + h * nf + h], z[nf + 1 + h * nf + h : end]
    ng = nf - O.GAMMA_PREV if gate == "summary" else nf
    gate = z[end:].reshape(-1, ng + 1)
    assert gate.shape == ((6, ng + 1) if base == "mixture" else (0, ng + 1))
    cases = [FuzzySupervisor.from_case(f"case{j}") for j in (1, 2, 3, 4)]
    mx = np.full((5, 3), -np.inf)
    for k, o in enumerate(seq):
        ef = np.log10(np.maximum(np.abs(o[:, O.BASE_ENERGY]), 1e-6))
        xdd = np.log10(np.maximum(np.abs(o[:, O.XDD_CMD]), 1e-6))
        now = np.stack([ef, xdd.max(axis=1), np.abs(o[:, O.SPEED_RATIO]).max(axis=1)], axis=1)
        mx = np.maximum(mx, now)
        for i in range(5):
            raw = np.concatenate([o[i, : O.GAMMA_PREV], [ef[i]], xdd[i], mx[i], [k]])
            phi = (raw - pol.mean) / pol.std
            f = w @ phi + c + v @ np.tanh(A @ phi + b)
            gk = [float(c._gamma(o[i : i + 1])[0]) for c in cases] + list(MIXTURE_FIXED)
            if base == "case":
                lb = np.log10(gk[0])
            else:
                a = gate[:, :-1] @ phi[nf - ng :] + gate[:, -1]
                lb = np.exp(a) @ np.log10(np.maximum(gk, 1e-5)) / np.exp(a).sum()
            want = np.clip(10 ** (lb + 0.7 * np.tanh(f)), 1e-5, 1.0)
            assert g[k, i] == pytest.approx(want, rel=1e-6)


def test_format_v1_policy_loads_and_behaves_as_before(tmp_path):
    """The shipped format /1 file (linear, current features) against its formula written out
    from the JSON: γ = clip(γ_case · 10^(s tanh(((φ − mean)/std)·w + c)), γ_min, 1)."""
    sup = make_supervisor("residual_v1")
    (path,) = resolve_supervisor("residual_v1").files
    data = json.loads(Path(path).read_text())
    assert data["format"] == FORMAT_V1 and (sup.feature_set, sup.hidden) == ("current", 0)
    obs = _obs()
    o = obs.astype(np.float64)
    phi = np.concatenate(
        [
            o[:, : O.GAMMA_PREV],
            np.log10(np.maximum(np.abs(o[:, [O.BASE_ENERGY]]), 1e-6)),
            np.log10(np.maximum(np.abs(o[:, O.XDD_CMD]), 1e-6)),
        ],
        axis=1,
    )
    z = ((phi - data["mean"]) / np.asarray(data["std"])) @ np.asarray(data["weights"])
    base = FuzzySupervisor.from_case(data["base_case"])._gamma(obs)
    want = np.clip(base * 10 ** (data["scale"] * np.tanh(z + data["bias"])), data["gamma_min"], 1)
    got = sup.predict(obs)[0].reshape(-1)
    np.testing.assert_allclose(got, want.astype(np.float32), rtol=1e-6)
    # stateless: the same observation gives the same γ at any step
    np.testing.assert_array_equal(sup.predict(obs)[0].reshape(-1), got)
    # saved again it is a format /2 file with the same behaviour
    back = ResidualFuzzy.from_file(sup.save(tmp_path / "v2.json"))
    np.testing.assert_array_equal(back.predict(obs)[0].reshape(-1), got)


def test_format_v2_roundtrip_and_errors(tmp_path):
    pol = _stateful_policy(hidden=2, base="mixture")
    path = pol.save(tmp_path / "p" / "policy.json")
    back = ResidualFuzzy.from_file(tmp_path / "p")
    assert (back.feature_set, back.hidden, back.base_kind) == ("stateful", 2, "mixture")
    seq = [_obs(n=3, seed=s) for s in range(5)]
    np.testing.assert_array_equal(_episode(back, seq), _episode(pol, seq))
    data = json.loads(path.read_text())
    nf = FEATURE_SETS["stateful"]
    for key, value, msg in (
        ("hidden", 3, f"params: expected {n_params(nf, 3, 'mixture')}"),
        ("base", "case", f"params: expected {n_params(nf, 2)}"),
        ("base", "oracle", "base must be one of"),
        ("gate_features", "some", "gate_features must be one of"),
        ("gate_features", "summary", f"params: expected {n_params(nf, 2, 'mixture', 'summary')}"),
        ("hidden", -1, r"hidden: must be an integer in \[0, 64\]"),
        ("hidden", 1.5, "hidden: must be an integer"),
        ("feature_set", "future", "feature_set must be one of"),
        ("format", "flexbase-residual-fuzzy/9", "format must be"),
        ("params", [0.0] * (n_params(nf, 2, "mixture") - 1) + [np.nan], "params: expected"),
    ):
        bad = tmp_path / f"bad_{key}.json"
        bad.write_text(json.dumps({**data, key: value}))
        with pytest.raises(ValueError, match=rf"bad_{key}\.json: {msg}"):
            ResidualFuzzy.from_file(bad)
    del data["feature_set"]
    (tmp_path / "missing.json").write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"missing keys \['feature_set'\]"):
        ResidualFuzzy.from_file(tmp_path / "missing.json")


@pytest.mark.parametrize("base", ["case", "mixture"])
def test_training_batch_equals_the_supervisor_on_the_env(base):
    """The trainer's candidate batch (one env per candidate × maneuver, one FeatureState) gives
    the same episodes as each candidate run alone as a supervisor by the harness' rollout."""
    from flexbase_env.maneuver import resolve_maneuvers
    from flexbase_env.metrics import episode_metrics
    from flexbase_env.rollout import rollout_batch

    mans = resolve_maneuvers(["random:2"], 77)
    a = _stateful_policy(hidden=2, seed=5, scale=0.5, base=base)
    z = np.random.default_rng(6).normal(0, 0.5, a.params.size)
    b = ResidualFuzzy(
        "case1", z, a.mean, a.std, feature_set="stateful", hidden=2, base=base, scale=0.5
    )
    pols = [a, b]  # one architecture and standardisation, two parameter rows
    pb = _Problem(mans, {"law": "rw_de", "weighting": "W1"}, 2, a)
    ef, peak, _bad = pb.run(np.stack([p.params for p in pols]))
    pb.envs.close()
    for j, pol in enumerate(pols):
        recs = rollout_batch(pol, 2, maneuver=mans, law="rw_de", weighting="W1")
        for i, r in enumerate(recs):
            m = episode_metrics(r)
            assert ef[j, i] == pytest.approx(m.Ef_integral, rel=1e-9)
            assert peak[j, i] == pytest.approx(m.peak_speed, rel=1e-9)


# --- the speed guard ---------------------------------------------------------------------------


def test_speed_guard_formula_and_bounds():
    """γ_min^(1 − ρ): no effect below ``on``, γ = 1 from ``full`` on, log-linear between, never
    lowers γ; a non-finite speed counts as ``full``."""
    from flexbase.supervisors.residual import speed_guard

    gmin, on, full = 1e-4, 0.6, 0.9
    s = np.array([0.0, 0.3, 0.6, 0.75, 0.9, 1.2, np.nan])
    obs = np.zeros((s.size, O.OBS_DIM))
    obs[:, O.SPEED_RATIO.start + 1] = -s  # the largest |ratio| counts, whatever its sign
    low = np.full(s.size, 1e-4)
    got = speed_guard(low, obs, on, full, gmin)
    np.testing.assert_allclose(got, [1e-4, 1e-4, 1e-4, 1e-2, 1.0, 1.0, 1.0], rtol=1e-12)
    high = np.full(s.size, 0.5)
    np.testing.assert_array_equal(speed_guard(high, obs, on, full, gmin)[:4], high[:4])


def test_speed_guard_roundtrip_and_errors(tmp_path):
    pol = _stateful_policy(hidden=0)
    assert pol.speed_guard is None
    d = pol.to_dict()
    d["speed_guard"] = [0.6, 0.9]
    guarded = ResidualFuzzy.from_dict(d)
    assert guarded.speed_guard == (0.6, 0.9)
    path = guarded.save(tmp_path / "p.json")
    assert ResidualFuzzy.from_file(path).speed_guard == (0.6, 0.9)
    obs = _obs()
    g0 = _episode(pol, [obs])[0]
    g1 = _episode(guarded, [obs])[0]
    s = np.abs(obs[:, O.SPEED_RATIO]).max(axis=1)
    assert (g1 >= g0).all() and np.array_equal(g1[s <= 0.6], g0[s <= 0.6])
    assert (g1[s >= 0.9] == 1.0).all()
    for bad in ([0.9, 0.6], [0.6], "fast", [0.0, 0.5], [0.5, 2.5]):
        with pytest.raises(ValueError, match="speed_guard"):
            ResidualFuzzy.from_dict({**d, "speed_guard": bad})
    with pytest.raises(ConfigError, match=r"residual_es.speed_guard"):
        validate_config({**TINY, "residual_es": {"speed_guard": [0.9, 0.6]}})
    with pytest.raises(ConfigError, match=r"residual_es.speed_guard"):
        validate_config({**TINY, "residual_es": {"speed_guard": [0.6]}})


def test_speed_guard_keeps_an_aggressive_correction_under_the_limit():
    """A correction pinned at −2 decades below fuzzy case 1 drives the robot past 135 °/s on T;
    the guard (on 0.6, full 0.9) keeps the same policy under the limit and stable."""
    from flexbase_env.metrics import episode_metrics
    from flexbase_env.rollout import rollout_batch

    rng = np.random.default_rng(1)
    kw = dict(scale=2.0, gamma_min=1e-5)
    args = ("case1", np.append(np.zeros(N_FEATURES), -20.0), rng.normal(0, 1, N_FEATURES))
    std = np.ones(N_FEATURES)
    free = ResidualFuzzy(*args, std, **kw)
    guarded = ResidualFuzzy(*args, std, speed_guard=(0.6, 0.9), **kw)
    m_free, m_guard = (
        episode_metrics(rollout_batch(p, 1, maneuver="T")[0]) for p in (free, guarded)
    )
    assert m_free.unstable or m_free.peak_speed > 135.0
    assert not m_guard.unstable and m_guard.peak_speed < 135.0


def test_deploy_time_guard_is_written_but_not_trained_with(tmp_path):
    """guard_in_training false: the same search as without a guard; the saved policies carry
    the guard."""
    es = {**TINY["residual_es"], "speed_guard": [0.6, 0.9]}
    runs = {}
    for name, extra in (("none", {"speed_guard": None}), ("deploy", {"guard_in_training": False})):
        cfg = {**TINY, "residual_es": {**es, **extra}}
        assert _train(tmp_path, tmp_path / name, cfg=cfg) == 0
        runs[name] = json.loads((tmp_path / name / "policy.json").read_text())
    assert runs["none"]["params"] == runs["deploy"]["params"]
    assert runs["none"]["speed_guard"] is None and runs["deploy"]["speed_guard"] == [0.6, 0.9]


def test_packaged_guard_policy_carries_its_guard():
    sup = make_supervisor("residual_guard")
    assert isinstance(sup, ResidualFuzzy)
    assert sup.speed_guard == (0.5, 0.85) and sup.scale == 2.0 and sup.stateful


def test_packaged_residual_rounds_load_with_their_architecture():
    """``residual`` is round 3 (scale features, summary gate), ``residual_v2`` round 2; both
    act from the same observations (finite γ in [γ_min, 1])."""
    want = {
        "residual": ("scale", "mixture", "summary", 102),
        "residual_v2": ("stateful", "mixture", "all", 182),
    }
    obs = _obs(n=6)
    for name, (fs, base, gate, n) in want.items():
        sup = make_supervisor(name)
        assert (sup.feature_set, sup.base_kind, sup.gate_features, sup.params.size) == (
            fs,
            base,
            gate,
            n,
        )
        g = sup.predict(obs, episode_start=np.ones(6, bool))[0]
        assert np.isfinite(g).all() and (g >= sup.gamma_min * (1 - 1e-6)).all() and (g <= 1).all()
