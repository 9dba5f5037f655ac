"""The Gymnasium environment ``FlexBase-v0``: checkers, construction,
vectorisation, determinism, episode end, info/observation consistency, action handling, render."""

from __future__ import annotations

import re
import warnings

import gymnasium as gym
import numpy as np
import pytest

import flexbase_env  # noqa: F401  (registers FlexBase-v0, -v1)
from flexbase_env import observation as O
from flexbase_env.config import V0_ENV_SETTINGS
from flexbase_env.env import FlexBaseEnv
from flexbase_env.maneuver import command

#: info keys the env documents (class docstring "Rewards"/"Episode End")
STEP_INFO_KEYS = {
    "t",
    "gamma",
    "u",
    "theta_dd_cmd",
    "q",
    "qd",
    "tau",
    "base_energy",
    "tracking_error",
    "B_norm",
    "sigma_min_J",
    "reward_energy",
    "reward_speed",
    "reward_termination",
    "termination_reason",
}
RESET_INFO_KEYS = {"t", "maneuver", "baseline_mean_energy", "base_energy", "q", "qd"}
TERMINATION_REASONS = {"", "joint_speed_limit", "singular_jacobian", "non_finite"}
CUSTOM = {"name": "custom", "payload_mass": 200.0, "d_m": [-0.5, 0.1], "T_m": 2.0}

#: checker warnings accepted by design: the action Box is [0, 1] (the weight γ, the
#: env's action). The observation Box declares the ±1e6 clip, so no bound warning.
ACCEPTED_WARNINGS = (re.compile(r"symmetric and normalized Box action space"),)


def act(g: float) -> np.ndarray:
    return np.array([g], dtype=np.float32)


def run(env, gammas, seed=None, options=None):
    """Reset then step with the γ sequence (cycled) until the episode ends; return arrays."""
    obs0, info0 = env.reset(seed=seed, options=options)
    obs, rew, infos = [obs0], [], []
    k = 0
    while True:
        o, r, term, trunc, info = env.step(act(gammas[k % len(gammas)]))
        obs.append(o)
        rew.append(r)
        infos.append(info)
        k += 1
        if term or trunc:
            return np.array(obs), np.array(rew), infos, info0, term, trunc


def _unexpected(records):
    return [
        str(w.message)
        for w in records
        if not any(p.search(str(w.message)) for p in ACCEPTED_WARNINGS)
    ]


# ---------------------------------------------------------------------------- checkers
def test_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("FlexBase-v1")
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not _unexpected(rec), _unexpected(rec)


def test_sb3_env_checker():
    from stable_baselines3.common.env_checker import check_env

    env = gym.make("FlexBase-v1", maneuver="Y", law="gpm", weighting="W3")
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        check_env(env.unwrapped, warn=True)
    assert not _unexpected(rec), _unexpected(rec)


# ---------------------------------------------------------------------------- construction
@pytest.mark.parametrize("maneuver", ["T", "Y", "random", CUSTOM])
def test_make_each_maneuver(maneuver):
    env = gym.make("FlexBase-v1", maneuver=maneuver, law="rw_de", weighting="W1")
    assert env.action_space == gym.spaces.Box(0.0, 1.0, (1,), np.float32)
    assert env.observation_space.shape == (O.OBS_DIM,)
    assert env.observation_space.dtype == np.float32
    obs, info = env.reset(seed=1)
    assert obs.shape == (O.OBS_DIM,) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)
    assert RESET_INFO_KEYS <= set(info)
    for _ in range(20):
        obs, r, term, trunc, info = env.step(act(0.5))
        assert env.observation_space.contains(obs)
        assert np.isfinite(r) and not term and not trunc
    expected_name = maneuver["name"] if isinstance(maneuver, dict) else maneuver
    assert env.unwrapped.maneuver.name == expected_name
    env.close()


def test_model_accessible_through_unwrapped():
    env = gym.make("FlexBase-v1", maneuver="T")
    env.reset(seed=0)
    model = env.unwrapped.model
    assert model.mass_matrix(model.reference_configuration).shape == (5, 5)
    assert model.payload_mass == pytest.approx(1133.98)


def test_make_vec_sync():
    envs = gym.make_vec("FlexBase-v1", num_envs=2, vectorization_mode="sync")
    obs, info = envs.reset(seed=[0, 1])
    assert obs.shape == (2, O.OBS_DIM) and obs.dtype == np.float32
    for _ in range(10):
        obs, r, term, trunc, info = envs.step(np.full((2, 1), 0.3, np.float32))
    assert obs.shape == (2, O.OBS_DIM) and r.shape == (2,)
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(r))
    assert not term.any() and not trunc.any()
    # same maneuver, same γ in both sub-envs: identical physics
    np.testing.assert_array_equal(obs[0], obs[1])
    envs.close()


# ---------------------------------------------------------------------------- determinism
@pytest.mark.parametrize("maneuver", ["T", "random"])
def test_seeded_determinism(maneuver):
    gammas = [0.0, 0.3, 1.0, 0.05, 0.7]
    a = run(gym.make("FlexBase-v1", maneuver=maneuver), gammas, seed=123)
    b = run(gym.make("FlexBase-v1", maneuver=maneuver), gammas, seed=123)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[3]["maneuver"] == b[3]["maneuver"]
    # the same env reset again with the same seed repeats itself too
    env = gym.make("FlexBase-v1", maneuver=maneuver)
    c = run(env, gammas, seed=123)
    d = run(env, gammas, seed=123)
    np.testing.assert_array_equal(c[0], a[0])
    np.testing.assert_array_equal(d[1], a[1])


def test_random_maneuver_seeds():
    env = gym.make("FlexBase-v1", maneuver="random")
    drawn = []
    for seed in range(4):
        env.reset(seed=seed)
        m = env.unwrapped.maneuver
        drawn.append((m.payload_mass, *m.d_m, m.T_m))
        env.reset(seed=seed)
        m2 = env.unwrapped.maneuver
        assert (m2.payload_mass, *m2.d_m, m2.T_m) == drawn[-1]
    assert len(set(drawn)) == len(drawn), drawn
    # unseeded resets continue the generator: a new maneuver each episode
    env.reset(seed=0)
    first = env.unwrapped.maneuver
    env.reset()
    assert env.unwrapped.maneuver != first


# ---------------------------------------------------------------------------- episode end
@pytest.mark.parametrize(
    "maneuver,kw,n_expected",
    [
        ("T", {}, 600),
        ("Y", {}, 700),
        ("T", {"dt": 0.02, "duration_factor": 1.5}, 225),
        (CUSTOM, {"duration_factor": 3.0}, 600),
    ],
)
def test_truncation_exactly_at_end_of_settling(maneuver, kw, n_expected):
    env = gym.make("FlexBase-v1", maneuver=maneuver, law="gpm", weighting="W2", **kw)
    obs, rew, infos, info0, term, trunc = run(env, [0.5])
    assert trunc and not term
    assert len(rew) == n_expected == env.unwrapped.n_steps
    cfg = env.unwrapped.config
    assert n_expected == round(cfg.duration_factor * env.unwrapped.maneuver.T_m / cfg.dt)
    assert infos[-1]["t"] == pytest.approx(n_expected * cfg.dt)
    assert all(i["termination_reason"] == "" for i in infos)


def test_reset_option_switches_maneuver():
    env = gym.make("FlexBase-v1", maneuver="T")
    _, rew, *_ = run(env, [1.0], options={"maneuver": "Y"})
    assert env.unwrapped.maneuver.name == "Y" and len(rew) == 700
    _, rew, *_ = run(env, [1.0])
    assert env.unwrapped.maneuver.name == "T" and len(rew) == 600


def test_termination_rw_de_tiny_gamma_on_T():
    env = gym.make("FlexBase-v1", maneuver="T", law="rw_de", weighting="W1")
    obs, rew, infos, _, term, trunc = run(env, [1e-5])
    assert term and not trunc
    n = len(rew)
    assert n < env.unwrapped.n_steps
    last = infos[-1]
    assert last["termination_reason"] == "joint_speed_limit"
    hard = np.deg2rad(env.unwrapped.config.hard_speed_limit_deg_s)
    assert np.max(np.abs(last["qd"][2:])) > hard
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
    w_term = env.unwrapped.config.reward.termination_weight
    assert last["reward_termination"] == pytest.approx(-w_term * (env.unwrapped.n_steps - n))
    assert last["reward_termination"] < 0
    assert rew[-1] == pytest.approx(
        last["reward_energy"] + last["reward_speed"] + last["reward_termination"]
    )
    # earlier steps carry no termination penalty
    assert all(i["reward_termination"] == 0 and i["termination_reason"] == "" for i in infos[:-1])


# ---------------------------------------------------------------------------- info / obs
@pytest.mark.parametrize("law,weighting", [("rw_de", "W1"), ("mm1", "W3"), ("baseline", "W2")])
def test_info_keys_finite_and_obs_consistent(law, weighting):
    env = gym.make("FlexBase-v1", maneuver="Y", law=law, weighting=weighting)
    obs, rew, infos, info0, term, trunc = run(env, [0.0, 0.2, 1.0, 0.6])
    assert trunc
    uw = env.unwrapped
    nominal = uw.model.base_nominal
    thdmax = np.deg2rad(uw.config.joint_speed_limit_deg_s)
    ef_ref = info0["baseline_mean_energy"]
    assert np.isfinite(ef_ref) and ef_ref > 0
    assert info0["t"] == 0.0 and info0["maneuver"] == "Y"
    np.testing.assert_array_equal(info0["q"], uw.model.reference_configuration)
    np.testing.assert_array_equal(info0["qd"], np.zeros(5))
    for k in (0, 1, 150, 349, len(infos) - 1):
        info, o = infos[k], obs[k + 1]
        assert STEP_INFO_KEYS <= set(info), STEP_INFO_KEYS - set(info)
        for key in STEP_INFO_KEYS - {"termination_reason"}:
            assert np.all(np.isfinite(info[key])), key
        assert info["termination_reason"] in TERMINATION_REASONS
        assert np.shape(info["q"]) == (5,) and np.shape(info["qd"]) == (5,)
        assert np.shape(info["tau"]) == (3,) and np.shape(info["theta_dd_cmd"]) == (3,)
        q, qd = info["q"], info["qd"]
        f32 = np.float32
        np.testing.assert_array_equal(o[O.THETAD], qd[2:].astype(f32))
        np.testing.assert_array_equal(o[O.SPEED_RATIO], (qd[2:] / thdmax).astype(f32))
        np.testing.assert_array_equal(o[O.P], (q[:2] - nominal).astype(f32))
        np.testing.assert_array_equal(o[O.PD], qd[:2].astype(f32))
        np.testing.assert_array_equal(o[O.THETA], q[2:].astype(f32))
        assert o[O.BASE_ENERGY] == f32(info["base_energy"] / ef_ref)
        assert o[O.B_NORM] == f32(info["B_norm"])
        assert o[O.SIGMA_MIN_J] == f32(info["sigma_min_J"])
        assert o[O.GAMMA_PREV] == f32(info["gamma"])
        # the current command only (eq. 126 at the time of the new state), never the future
        np.testing.assert_allclose(
            o[O.XDD_CMD], command(uw.maneuver, info["t"]), rtol=1e-6, atol=1e-7
        )
        assert info["reward_energy"] == pytest.approx(
            -uw.config.reward.energy_weight * info["base_energy"] / ef_ref
        )
        assert rew[k] == pytest.approx(
            info["reward_energy"] + info["reward_speed"] + info["reward_termination"]
        )
    assert obs[0][O.GAMMA_PREV] == 0.0
    assert infos[2]["gamma"] == 1.0 and infos[1]["gamma"] == pytest.approx(0.2)
    # the baseline applies no redundancy control
    if law == "baseline":
        assert all(i["u"] == 0.0 for i in infos)


def test_speed_penalty_term():
    env = gym.make("FlexBase-v1", maneuver="T", joint_speed_limit_deg_s=5.0)
    _, _, infos, *_ = run(env, [1.0])
    thd = np.deg2rad(5.0)
    w = env.unwrapped.config.reward.speed_weight
    hit = [i for i in infos if np.max(np.abs(i["qd"][2:])) > thd]
    assert hit, "the 5 deg/s limit should be exceeded on T"
    for i in hit[:5] + hit[-5:]:
        excess = np.maximum(0.0, np.abs(i["qd"][2:]) / thd - 1.0)
        assert i["reward_speed"] == pytest.approx(-w * np.sum(excess**2))
        assert i["reward_speed"] < 0


# ---------------------------------------------------------------------------- action
@pytest.mark.parametrize("outside,inside", [(1.7, 1.0), (-0.3, 0.0), (1e9, 1.0)])
def test_gamma_clipping(outside, inside):
    a = run(gym.make("FlexBase-v1", maneuver="T", law="mm1"), [outside, 0.4])
    b = run(gym.make("FlexBase-v1", maneuver="T", law="mm1"), [inside, 0.4])
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2][0]["gamma"] == inside
    assert a[0][1][O.GAMMA_PREV] == np.float32(inside)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_raises(bad):
    env = gym.make("FlexBase-v1")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"γ|action"):
        env.unwrapped.step(np.array([bad], np.float32))
    # the env is still usable afterwards
    obs, r, *_ = env.unwrapped.step(act(0.5))
    assert np.all(np.isfinite(obs)) and np.isfinite(r)


@pytest.mark.parametrize(
    "bad", [np.zeros(2, np.float32), np.zeros(0, np.float32), np.zeros((2, 1), np.float32)]
)
def test_wrong_action_shape_raises(bad):
    env = FlexBaseEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape"):
        env.step(bad)


def test_python_scalar_and_list_actions_accepted():
    env = FlexBaseEnv()
    env.reset(seed=0)
    o1, r1, *_ = env.step([0.5])
    env.reset(seed=0)
    o2, r2, *_ = env.step(np.float64(0.5))
    np.testing.assert_array_equal(o1, o2)
    assert r1 == r2


def test_step_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        FlexBaseEnv().step(act(0.5))
    with pytest.raises((RuntimeError, gym.error.ResetNeeded)):
        gym.make("FlexBase-v1").step(act(0.5))


# ---------------------------------------------------------------------------- render
def test_render_rgb_array():
    env = gym.make("FlexBase-v1", maneuver="Y", render_mode="rgb_array")
    env.reset(seed=0)
    f0 = env.render()
    assert isinstance(f0, np.ndarray) and f0.dtype == np.uint8
    assert f0.ndim == 3 and f0.shape[2] == 3 and f0.shape[0] > 100 and f0.shape[1] > 100
    renderer = env.unwrapped._renderer
    assert renderer is not None
    for _ in range(100):
        env.step(act(0.5))
    f1 = env.render()
    assert f1.shape == f0.shape
    assert env.unwrapped._renderer is renderer  # figure created once and reused
    assert len(env.unwrapped._ee_trace) == 101  # reset + one point per step
    assert not np.array_equal(f0, f1)  # the chain moved and the trace grew
    assert len(np.unique(f1.reshape(-1, 3), axis=0)) > 10  # not a blank frame
    env.close()
    assert env.unwrapped._renderer is None


def test_render_mode_validation():
    with pytest.raises(ValueError, match="render_mode"):
        FlexBaseEnv(render_mode="human")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's own "not in render_modes" warning
        with pytest.raises(ValueError, match="render_mode"):
            gym.make("FlexBase-v1", render_mode="ansi")
    env = gym.make("FlexBase-v1")
    env.reset(seed=0)
    assert env.unwrapped.render() is None  # no render mode: nothing drawn
    env.step(act(0.5))
    assert len(env.unwrapped._ee_trace) == 1  # no trace kept without a render mode


def test_non_finite_termination_info_finite():
    """RPA-DE at γ = 0 on T (pure base control, unstable) with the hard speed limit raised
    diverges: the step ends with ``non_finite`` and the state is restored to the last finite one.
    Observation, reward AND the numeric info entries must then describe that finite state (no
    NaN/inf anywhere). (An unreachable maneuver, used before, is now rejected at construction.)
    The divergence to a non-finite state is FlexBase-v0's (at control_dt = 1 ms the joint speed
    passes even 1e5 °/s first), so the v0 settings are pinned."""
    env = FlexBaseEnv(
        maneuver="T",
        law="rpa_de",
        weighting="W2",
        hard_speed_limit_deg_s=1e5,
        defaults=V0_ENV_SETTINGS,
    )
    obs, rew, infos, info0, term, trunc = run(env, [0.0])
    last = infos[-1]
    assert term and last["termination_reason"] == "non_finite"
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
    assert np.all(np.isfinite(last["q"])) and np.all(np.isfinite(last["qd"]))
    bad = [k for k in STEP_INFO_KEYS - {"termination_reason"} if not np.all(np.isfinite(last[k]))]
    assert not bad, f"non-finite info entries after a non_finite termination: {bad}"
    # the observation describes the same (restored) state as info (entries clipped to ±1e6)
    ef = np.clip(last["base_energy"] / info0["baseline_mean_energy"], -1e6, 1e6)
    assert obs[-1][O.BASE_ENERGY] == np.float32(ef)


def test_baseline_subtracted_reward_is_zero_for_the_baseline_and_shifts_by_a_constant():
    """With reward.baseline_subtract the energy term is −(E_f − E_f,base(t))/Ē_f,base: zero at
    every step for the baseline law itself, and for any other law the return differs from the
    default one by the (γ-independent) baseline return."""
    import gymnasium as gym

    sub = {"reward": {"baseline_subtract": True}}
    env = gym.make("FlexBase-v1", maneuver="Y", law="baseline", config=sub)
    env.reset(seed=0)
    terms = []
    while True:
        _, _, te, tr, info = env.step([0.3])
        terms.append(info["reward_energy"])
        if te or tr:
            break
    assert len(terms) == env.unwrapped.n_steps
    np.testing.assert_array_equal(terms, 0.0)

    def energy_return(config, gamma):
        e = gym.make("FlexBase-v1", maneuver="Y", law="gpm", weighting="W1", config=config)
        e.reset(seed=0)
        total = 0.0
        while True:
            _, _, te, tr, info = e.step([gamma])
            total += info["reward_energy"]
            if te or tr:
                return total

    n = env.unwrapped.n_steps  # the default baseline return is −n (E_f / its own mean, summed)
    for g in (0.05, 1.0):
        shift = energy_return(sub, g) - energy_return(None, g)
        assert shift == pytest.approx(n, rel=1e-9)


def test_random_maneuvers_are_the_envs_draws_after_a_seeded_reset():
    """maneuver.random_maneuvers(n, seed) is what training and evaluation use to name a seeded
    set: it must equal what a ``maneuver="random"`` env plays after ``reset(seed=seed)``."""
    from flexbase_env.maneuver import random_maneuvers

    env = gym.make("FlexBase-v1", maneuver="random")
    played = []
    for i in range(4):
        env.reset(seed=123 if i == 0 else None)
        played.append(env.unwrapped.maneuver)
    assert random_maneuvers(4, 123) == played
    assert random_maneuvers(4, 124) != played
