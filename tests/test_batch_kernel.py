"""The structure-of-arrays batch kernel against the scalar kernel it mirrors, and its sincos.

The scalar kernel (flexbase_env.simulator.advance_batch / schedule.run_schedule) is the one the
physics tests check against independent derivations; the batch kernel must reproduce it bit for
bit (same floating-point operations, vectorised across envs).
"""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest
from numba import njit

import flexbase_env  # noqa: F401  (registers the envs)
from flexbase_env.batch_kernel import (
    advance_soa,
    advance_soa_parallel,
    from_soa,
    soa_column,
    to_soa,
)
from flexbase_env.kinematics import pinv_2x3
from flexbase_env.params import P_NCTRL, P_NSUB
from flexbase_env.schedule import run_schedule, run_schedules_soa
from flexbase_env.simulator import NON_FINITE, OK, advance_batch
from flexbase_env.trig import sincos

COMBOS = list(itertools.product(["baseline", "gpm", "mm1", "rpa_de", "rw_de"], ["W1", "W2", "W3"]))


@njit(cache=False)
def _sincos_array(x, s, c):
    for i in range(x.shape[0]):
        s[i], c[i] = sincos(x[i])


def test_sincos_within_one_ulp_of_libm():
    rng = np.random.default_rng(1)
    x = np.concatenate(
        [
            rng.uniform(-10, 10, 200_000),
            rng.uniform(-1e5, 1e5, 20_000),
            np.arange(-64, 65) * (np.pi / 4),  # quadrant boundaries
            [0.0, -0.0, 1e-300, np.pi / 2, np.pi, 3 * np.pi / 2],
        ]
    )
    s = np.empty_like(x)
    c = np.empty_like(x)
    _sincos_array(x, s, c)
    # 1 ulp of a result in [-1, 1] is at most 2.2e-16 (the quadrant boundaries carry the
    # rounding of the input multiple of π/4 itself)
    assert np.max(np.abs(s - np.sin(x))) <= 2.3e-16
    assert np.max(np.abs(c - np.cos(x))) <= 2.3e-16
    bad = np.array([np.nan, np.inf, -np.inf])
    s = np.empty(3)
    c = np.empty(3)
    _sincos_array(bad, s, c)
    assert np.isnan(s).all() and np.isnan(c).all()


@pytest.mark.parametrize(
    "J",
    [
        np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),  # J Jᵀ = I: eigenvectors undetermined
        np.array([[0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]),
        np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0]]),  # rank 1
        np.array([[0.3, -1.2, 0.5], [0.0, 0.0, 0.0]]),  # a zero row
        np.zeros((2, 3)),
    ],
)
def test_pinv_special_cases_against_numpy(J):
    Jp = np.empty((3, 2))
    smax, smin = pinv_2x3(J, 1e-8, Jp)
    np.testing.assert_allclose(Jp, np.linalg.pinv(J, rcond=1e-8), atol=1e-14)
    sv = np.linalg.svd(J, compute_uv=False)
    assert smax == pytest.approx(sv[0], abs=1e-14)
    assert smin == pytest.approx(sv[1], abs=1e-7)


def _vector_state(env_id, maneuvers, seed=0, **kw):
    n = len(COMBOS) * len(maneuvers)
    ve = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        law=[c[0] for c in COMBOS] * len(maneuvers),
        weighting=[c[1] for c in COMBOS] * len(maneuvers),
        maneuver=[m for m in maneuvers for _ in COMBOS],
        **kw,
    )
    ve.reset(seed=seed)
    u = ve.unwrapped
    x, d = from_soa(u._X, n), from_soa(u._D, n)
    arrays = dict(x=x, xp=x.copy(), d=d, dp=d.copy(), k=u._k, obs=u._obs)
    fixed = (from_soa(u._P, n), u._hard, u._tol, u._ef_ref)
    ve.close()
    return n, fixed, arrays


def _run_both(kernel, n, fixed, arrays, steps, rng, corrupt=None):
    """The scalar kernel (rows per env) and the batch kernel (blocked structure of arrays)
    from the same start: state, diagnostics, step counts, observations and status equal
    after every step."""
    prm, hard, tol, ef_ref = fixed
    a = {k: v.copy() for k, v in arrays.items()}
    b = dict(X=to_soa(a["x"]), D=to_soa(a["d"]), k=a["k"].copy(), obs=a["obs"].copy())
    P = to_soa(prm)
    np.testing.assert_array_equal(from_soa(P, n), prm)  # the layout round trip
    act_a = np.ones(n, bool)
    act_a[1] = False  # an inactive row is left untouched
    act_b = act_a.copy()
    st_a = np.zeros(n, np.int64)
    st_b = np.zeros(n, np.int64)
    ended = np.zeros(n, bool)
    seen = set()
    for t in range(steps):
        if corrupt is not None and t == corrupt:
            a["x"][2, 6] = np.nan  # a non-finite state: restored by both kernels
            soa_column(b["X"], n, 2)[6] = np.nan
        g = 10 ** rng.uniform(-4, 0, n)
        advance_batch(
            prm,
            a["x"],
            a["xp"],
            a["d"],
            a["dp"],
            a["k"],
            g,
            hard,
            tol,
            ef_ref,
            a["obs"],
            act_a,
            st_a,
        )
        kernel(P, b["X"], b["D"], b["k"], g, hard, tol, ef_ref, b["obs"], act_b, st_b)
        for key, va, vb in (
            ("x", a["x"], from_soa(b["X"], n)),
            ("diag", a["d"], from_soa(b["D"], n)),
            ("k", a["k"], b["k"]),
            ("obs", a["obs"], b["obs"]),
            ("status", st_a, st_b),
        ):
            np.testing.assert_array_equal(va, vb, err_msg=f"{key} at step {t}")
        seen.update(int(v) for v in st_a[act_a])
        ended |= act_a & (st_a != OK)
        act_a &= st_a == OK
        act_b &= st_b == OK
    return ended, seen


@pytest.mark.parametrize("env_id", ["FlexBase-v1", "FlexBase-v0"])
def test_batch_kernel_bit_identical_to_scalar(env_id):
    """Every law x weighting, T and two random maneuvers, random γ per env and step (some envs
    end at different steps), an inactive row, the B⁺ metric of the version (modal on v1,
    joint on v0)."""
    # a termination speed just above the 135 °/s limit, so that envs end at different steps
    n, fixed, arrays = _vector_state(
        env_id, ["T", "random", "random"], hard_speed_limit_deg_s=136.0
    )
    steps = 150 if env_id == "FlexBase-v1" else 400
    ended, _ = _run_both(advance_soa, n, fixed, arrays, steps, np.random.default_rng(3))
    assert 0 < ended.sum() < n  # terminations happened, at different steps, not everywhere


def test_parallel_blocks_and_restore_bit_identical():
    """More than one block of 128 rows (threads), and a non-finite state restored by both."""
    n, fixed, arrays = _vector_state("FlexBase-v0", ["random"] * 10, seed=5, dt=0.02)
    assert n > 128
    _, seen = _run_both(
        advance_soa_parallel, n, fixed, arrays, 30, np.random.default_rng(4), corrupt=3
    )
    assert NON_FINITE in seen


def test_joint_metric_on_v1_sampling_bit_identical():
    n, fixed, arrays = _vector_state("FlexBase-v1", ["Y"], wrench_metric="joint", substeps=2)
    _run_both(advance_soa, n, fixed, arrays, 40, np.random.default_rng(6))


def test_mixed_sampling_per_env_bit_identical():
    """Envs of one batch with different control periods per step and RK4 sub-steps."""
    n = len(COMBOS)
    sampling = [(None, 4), (0.005, 1), (0.0025, 2)] * (n // 3)
    _, fixed, arrays = _vector_state(
        "FlexBase-v1",
        ["Y"],
        control_dt=[c for c, _ in sampling],
        substeps=[s for _, s in sampling],
        hard_speed_limit_deg_s=136.0,
    )
    prm = fixed[0]
    assert len({(p[P_NCTRL], p[P_NSUB]) for p in prm}) == 3  # the sampling differs by row
    _run_both(advance_soa, n, fixed, arrays, 60, np.random.default_rng(8))


def test_schedules_bit_identical_to_scalar_episodes():
    env = gym.make("FlexBase-v1", maneuver="Y").unwrapped
    env.reset(seed=0)
    x0 = env._x.copy()
    rng = np.random.default_rng(7)
    n_steps = env.n_steps
    gammas = 10 ** rng.uniform(-5, 0, (140, 1)) * np.ones((1, n_steps))
    gammas[:, n_steps // 2 :] = 10 ** rng.uniform(-5, 0, (140, 1))  # a switch mid-episode
    out = [np.zeros(140), np.zeros(140), np.zeros(140, np.int64), np.zeros(140, np.int64)]
    run_schedules_soa(env.prm, x0, gammas, env._hard_limit, 1e-3, *out)
    statuses = set()
    for i in range(140):
        ref = run_schedule(env.prm, x0, gammas[i], env._hard_limit, 1e-3)
        assert (out[0][i], out[1][i], out[2][i], out[3][i]) == ref
        statuses.add(ref[2])
    assert OK in statuses and len(statuses) > 1  # stable and ended episodes both covered
