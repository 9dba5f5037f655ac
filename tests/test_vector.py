"""The batched vector env against N single envs (Gymnasium's SyncVectorEnv of ``FlexBase-v0``,
which steps each single env in Python and applies Gymnasium's own autoreset rules)."""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import flexbase_env  # noqa: F401  (registers FlexBase-v0, -v1)
from flexbase_env.laws import LAWS, WEIGHTINGS
from flexbase_env.vector import FlexBaseVectorEnv

TOL = dict(rtol=1e-12, atol=1e-12)
SHORT = {"name": "short", "payload_mass": 800.0, "d_m": [-0.5, 0.1], "T_m": 0.5}  # 100 steps


def _sync(kwargs: list[dict], mode: AutoresetMode) -> SyncVectorEnv:
    return SyncVectorEnv(
        [functools.partial(gym.make, "FlexBase-v1", **kw) for kw in kwargs], autoreset_mode=mode
    )


def _per_env(kwargs: list[dict]) -> dict:
    """The per-env lists of the batched env from one kwargs dict per env."""
    return {k: [kw[k] for kw in kwargs] for k in kwargs[0]}


def _assert_same(a, b, where: str) -> None:
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (where, sorted(set(a) ^ set(b)))
        for k in a:
            _assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and b.dtype == object and a.shape == b.shape, where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            if x is None or isinstance(x, str):
                assert x == y, (where, i, x, y)
            else:
                _assert_same(x, y, f"{where}[{i}]")
    else:
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape and a.dtype == b.dtype, (
            where,
            a.shape,
            b.shape,
            a.dtype,
            b.dtype,
        )
        if a.dtype == np.bool_:
            np.testing.assert_array_equal(a, b, err_msg=where)
        else:
            np.testing.assert_allclose(a, b, err_msg=where, **TOL)


def _compare(
    kwargs: list[dict], actions: np.ndarray, mode=AutoresetMode.NEXT_STEP, seed=0, **vec_kw
) -> dict:
    """Step both vector envs with the same actions; assert every output equal. Returns counts of
    the episode ends seen (terminations, truncations, distinct steps with a termination)."""
    n = len(kwargs)
    ref = _sync(kwargs, mode)
    vec = FlexBaseVectorEnv(num_envs=n, autoreset_mode=mode, **_per_env(kwargs), **vec_kw)
    _assert_same(vec.reset(seed=seed), ref.reset(seed=seed), "reset")
    term_steps, n_term, n_trunc = set(), 0, 0
    for t, a in enumerate(actions):
        out_v = vec.step(a)
        out_r = ref.step(a)
        for name, x, y in zip(
            ("obs", "reward", "terminated", "truncated", "info"), out_v, out_r, strict=True
        ):
            _assert_same(x, y, f"step {t} {name}")
        if out_r[2].any():
            term_steps.add(t)
        n_term += int(out_r[2].sum())
        n_trunc += int(out_r[3].sum())
    ref.close()
    vec.close()
    return {"terminations": n_term, "truncations": n_trunc, "termination_steps": len(term_steps)}


def _random_gammas(rng, steps: int, n: int) -> np.ndarray:
    """Log-uniform γ in [1e-5, 1], a few outside [0, 1] (clipped by both envs)."""
    g = 10.0 ** rng.uniform(-5.0, 0.0, (steps, n, 1))
    g[rng.random((steps, n, 1)) < 0.05] = -0.2
    g[rng.random((steps, n, 1)) < 0.05] = 1.3
    return g.astype(np.float32)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_every_law_and_weighting_equals_single_envs(mode):
    """All 15 law × weighting pairs in one batch (law and weighting per env), three maneuvers,
    random γ: episodes end by instability and by truncation at different steps, and reset."""
    maneuvers = ["T", "Y", SHORT]
    kwargs = [
        {"law": law, "weighting": w, "maneuver": maneuvers[i % 3]}
        for i, (law, w) in enumerate((lw, ww) for lw in LAWS for ww in WEIGHTINGS)
    ]
    actions = _random_gammas(np.random.default_rng(1), 260, len(kwargs))
    seen = _compare(kwargs, actions, mode)
    # the scenario exercises what it claims: several terminations at different steps, truncations
    assert seen["terminations"] >= 3 and seen["termination_steps"] >= 2, seen
    assert seen["truncations"] >= 2, seen


def test_random_maneuvers_seeded_per_env_and_reward_options():
    """maneuver='random' draws per env from its own generator (seed + i), across autoresets;
    baseline_subtract and reward weights per env."""
    n = 6
    kwargs = [
        {
            "maneuver": "random",
            "duration_factor": 1.0 if i % 2 else 1.2,
            "reward": {"baseline_subtract": bool(i % 2), "speed_weight": 1.0 + i},
        }
        for i in range(n)
    ]
    g = np.random.default_rng(2).uniform(0.05, 1.0, (700, n, 1)).astype(np.float32)
    seen = _compare(kwargs, g, AutoresetMode.NEXT_STEP, seed=7)
    assert seen["truncations"] >= n, seen  # every env went through at least one new draw


def test_fidelity_options_per_env():
    """control_dt (dt = n·control_dt), the B⁺ metric and the payload inertia, per env."""
    heavy = {**SHORT, "payload_inertia": 300.0}
    kwargs = [
        {"control_dt": cdt, "wrench_metric": wm, "modal_mass": mm, "maneuver": m}
        for cdt, wm, mm, m in [
            (None, "joint", "structure", SHORT),
            (0.005, "modal", "structure", heavy),
            (0.0025, "modal", "coupled", "T"),
            (0.005, "joint", "coupled", heavy),
        ]
    ]
    g = _random_gammas(np.random.default_rng(5), 150, len(kwargs))
    seen = _compare(kwargs, g, AutoresetMode.NEXT_STEP, seed=1)
    assert seen["terminations"] + seen["truncations"] >= 2, seen


def test_parallel_kernel_and_disabled_autoreset_with_reset_mask():
    n = 4
    kwargs = [{"maneuver": SHORT, "law": law} for law in ("rw_de", "gpm", "mm1", "rpa_de")]
    ref = _sync(kwargs, AutoresetMode.DISABLED)
    vec = FlexBaseVectorEnv(
        num_envs=n, autoreset_mode="Disabled", parallel=True, **_per_env(kwargs)
    )
    _assert_same(vec.reset(seed=3), ref.reset(seed=3), "reset")
    g = np.random.default_rng(4).uniform(0.0, 1.0, (n, 1)).astype(np.float32)
    resets = 0
    for t in range(250):
        out_v, out_r = vec.step(g), ref.step(g)
        for x, y in zip(out_v, out_r, strict=True):
            _assert_same(x, y, f"step {t}")
        ended = out_r[2] | out_r[3]
        if ended.any():
            with pytest.raises(RuntimeError, match="reset_mask"):
                vec.step(g)
            opts = {"reset_mask": ended.copy()}
            _assert_same(vec.reset(options=dict(opts)), ref.reset(options=dict(opts)), "reset_mask")
            resets += 1
    assert resets >= 2


def test_make_vec_entry_point_spaces_and_render():
    envs = gym.make_vec(
        "FlexBase-v1",
        num_envs=3,
        vectorization_mode="vector_entry_point",
        render_mode="rgb_array",
        maneuver="Y",
    )
    assert isinstance(envs.unwrapped, FlexBaseVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.action_space.shape == (3, 1) and envs.observation_space.shape == (3, 19)
    single = gym.make("FlexBase-v1", render_mode="rgb_array", maneuver="Y")
    obs, _ = envs.reset(seed=0)
    single.reset(seed=0)
    for _ in range(5):
        obs, *_ = envs.step(np.full((3, 1), 0.2, np.float32))
        single.step(np.array([0.2], np.float32))
    assert envs.observation_space.contains(obs)
    np.testing.assert_array_equal(envs.render(), single.render())
    envs.close()
    single.close()


def test_bad_arguments_name_the_field():
    with pytest.raises(ValueError, match="num_envs"):
        FlexBaseVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="law: a list"):
        FlexBaseVectorEnv(num_envs=2, law=["gpm"])
    with pytest.raises(ValueError, match="autoreset_mode"):
        FlexBaseVectorEnv(num_envs=2, autoreset_mode="sometimes")
    with pytest.raises(flexbase_env.ConfigError, match="dt"):
        FlexBaseVectorEnv(num_envs=2, dt=[0.01, -1.0])
    env = FlexBaseVectorEnv(num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 1)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\[1\]"):
        env.step(np.array([[0.1], [np.nan]]))
    with pytest.raises(ValueError, match="actions"):
        env.step(np.zeros((3, 1)))
