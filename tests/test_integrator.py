"""One sampling period of the simulator's held-acceleration RK4 against scipy's DOP853.

The reference right-hand side is written here from eq. (51) with numpy:
p̈ = M_pp⁻¹(−Dṗ − Kp − M_pθ θ̈ − h_p − g_p), θ̈ held; it uses only the model's M, h, g (checked
against an independent Lagrangian in test_dynamics) and K, D.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import env_config
from scipy.integrate import solve_ivp

from flexbase_env import dynamics as dyn
from flexbase_env import simulator
from flexbase_env.maneuver import named_maneuver
from flexbase_env.params import D_THDD, N_DIAG

SAMPLE_STEPS = (40, 75, 110, 150, 200, 260)  # t = 0.4 … 2.6 s of the 3 s T maneuver


def _rhs(model, thdd):
    K = model.stiffness_matrix
    D = model.damping_matrix
    qn = model.base_nominal

    def f(_t, x):
        q, qd = x[:5], x[5:]
        M = model.mass_matrix(q)
        h = model.bias_forces(q, qd)
        g = model.gravity_forces(q)
        rhs = -D @ qd[:2] - K @ (q[:2] - qn) - M[:2, 2:] @ thdd - h[:2] - g[:2]
        pdd = np.linalg.solve(M[:2, :2], rhs)
        return np.concatenate([qd, pdd, thdd])

    return f


@pytest.fixture(scope="module")
def maneuver_states(model_T):
    """(x_k, θ̈_k) at several samples of a T maneuver under RW-DE, γ = 0.5 (large motion)."""
    env = env_config(law="rw_de", weighting="W1")
    man = named_maneuver("T")
    prm = simulator.episode_params(model_T, man, env)
    x = np.concatenate([model_T.reference_configuration, np.zeros(5)])
    diag = np.zeros(N_DIAG)
    out = []
    for k in range(max(SAMPLE_STEPS) + 1):
        x_before = x.copy()
        st = simulator.step(
            prm, x, k, 0.5, np.deg2rad(env.hard_speed_limit_deg_s), env.sigma_min_tol, diag
        )
        assert st == simulator.OK
        if k in SAMPLE_STEPS:
            out.append((x_before, diag[D_THDD : D_THDD + 3].copy(), x.copy()))
    return prm, env, out


def _reference(model, x0, thdd, dt):
    sol = solve_ivp(_rhs(model, thdd), (0.0, dt), x0, method="DOP853", rtol=1e-12, atol=1e-14)
    assert sol.success
    return sol.y[:, -1]


def _err(x, xr, x0):
    """Error of the increment over the period, relative to the size of the increment, per block
    (p, ṗ, θ, θ̇): the base deflection is ~1e-3 rad, so a plain ‖x‖-relative error would hide it."""
    errs = []
    for sl in (slice(0, 2), slice(5, 7), slice(2, 5), slice(7, 10)):
        inc = np.abs(xr[sl] - x0[sl]).max()
        errs.append(np.abs(x[sl] - xr[sl]).max() / max(inc, 1e-300))
    return max(errs)


def test_states_have_large_motion(maneuver_states):
    _, _, states = maneuver_states
    thd = np.array([x[7:] for x, _, _ in states])
    assert np.abs(thd).max() > 0.2  # rad/s
    assert np.abs(np.array([th for _, th, _ in states])).max() > 0.1  # rad/s²


def test_one_period_matches_dop853(model_T, maneuver_states):
    """Default substeps: RK4 local error ~ n (ω₂h)⁵/120 ≈ 2e-10 of the oscillation; 1e-6 relative
    to the increment over the period leaves room for the forced part."""
    prm, env, states = maneuver_states
    worst = 0.0
    for x0, thdd, x_sim in states:
        xr = _reference(model_T, x0, thdd, env.dt)
        worst = max(worst, _err(x_sim, xr, x0))
        # the same with the bare integrator
        x = x0.copy()
        dyn.integrate(prm, x, thdd, env.dt, env.substeps)
        np.testing.assert_array_equal(x, x_sim)
    print(f"\nsubsteps={env.substeps}: worst relative error of one period = {worst:.3e}")
    assert worst < 1e-6


def test_rk4_fourth_order_convergence(model_T, maneuver_states):
    prm, env, states = maneuver_states
    subs = (1, 2, 4, 8)
    errs = np.zeros((len(states), len(subs)))
    for i, (x0, thdd, _) in enumerate(states):
        xr = _reference(model_T, x0, thdd, env.dt)
        for j, n in enumerate(subs):
            x = x0.copy()
            dyn.integrate(prm, x, thdd, env.dt, n)
            errs[i, j] = _err(x, xr, x0)
    worst = errs.max(axis=0)
    print(
        "\nworst one-period relative error per substeps:",
        ", ".join(f"{n}: {e:.3e}" for n, e in zip(subs, worst, strict=True)),
    )
    ratios = errs[:, :-1] / errs[:, 1:]
    print("error ratios per halving (rows = states):\n", np.array2string(ratios, precision=2))
    # DOP853 at rtol 1e-12 is good to ~1e-11 of the increment: only ratios whose finer error
    # is well above that floor are meaningful
    floor = 1e-10
    ok = errs[:, 1:] > 10 * floor
    assert ok.sum() >= len(states)  # enough meaningful ratios
    r = ratios[ok]
    # 4th order: 2⁴ = 16 per halving; generous band for pre-asymptotic behaviour
    assert np.all((r > 10.0) & (r < 26.0)), r
    assert np.median(r) == pytest.approx(16.0, rel=0.15)
