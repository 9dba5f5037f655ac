"""Redundancy laws of Table III (eqs. 104, 117–120) against an independent numpy transcription.

The transcription below uses its own kinematics (conftest.IndependentChain: complex-step J,
J̇ by differences, S from numpy's SVD with an arbitrary sign, J⁺ = numpy.linalg.pinv) and G by
finite differences of M, so it shares no code path with the compiled kernel except M and h
(which test_dynamics checks against an independent Lagrangian).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PAYLOAD_T, env_config, random_states

from flexbase_env import laws, simulator
from flexbase_env.config import LAWS, WEIGHTINGS, ManeuverConfig
from flexbase_env.config import REDUNDANCY_LAWS as ACTIVE
from flexbase_env.maneuver import named_maneuver
from flexbase_env.params import D_EF, N_DIAG


# ------------------------------------------------------------------ helpers
def _prm(model, law="gpm", weighting="W1", maneuver=None, **env_kw):
    env = env_config(law=law, weighting=weighting, **env_kw)
    return simulator.episode_params(model, maneuver or named_maneuver("T"), env), env


def kernel_law(model, prm, q, qd, xdd, gamma, law, weighting):
    """laws.redundancy_law with inputs built from the model; returns a dict of its outputs."""
    out = np.zeros(laws.N_LAW_OUT)
    laws.redundancy_law(
        prm,
        np.asarray(q, float),
        np.asarray(qd, float),
        model.mass_matrix(q),
        model.bias_forces(q, qd),
        np.asarray(xdd, float),
        float(gamma),
        laws.law_id(law),
        laws.weighting_id(weighting),
        out,
    )
    return dict(
        u=out[laws.L_U],
        thdd_p=out[laws.L_THDD_P : laws.L_THDD_P + 3].copy(),
        thdd=out[laws.L_THDD : laws.L_THDD + 3].copy(),
        S=out[laws.L_S : laws.L_S + 3].copy(),
        B=out[laws.L_B : laws.L_B + 2].copy(),
        bnorm=out[laws.L_BNORM],
        smin=out[laws.L_SIGMA_MIN],
        smax=out[laws.L_SIGMA_MAX],
        u_gpm=out[laws.L_U_GPM],
    )


def _G_fd(model, q, pd, e=1e-5):
    """G column j = (∂M_pp/∂θ_j) ṗ, central differences of M (rel. error ~1e-10)."""
    G = np.empty((2, 3))
    for j in range(3):
        d = np.zeros(5)
        d[2 + j] = e
        dM = (model.mass_matrix(q + d) - model.mass_matrix(q - d)) / (2 * e)
        G[:, j] = dM[:2, :2] @ pd
    return G


def numpy_law(model, ref, env, q, qd, xdd, gamma, law, weighting, sign=1.0):
    """Table III written out with numpy. ``sign`` flips the (arbitrary) null-space vector.
    Returns (u, S, θ̈, scale) where scale bounds the magnitude of the terms summed into u."""
    q = np.asarray(q, float)
    qd = np.asarray(qd, float)
    th, thd, pd = q[2:], qd[2:], qd[:2]
    J = ref.robot_jacobian(th)
    Jd = ref.robot_jacobian_rate(th, thd)
    thdd_p = np.linalg.pinv(J) @ (np.asarray(xdd, float) - Jd @ thd)
    S = np.linalg.svd(J)[2][-1] * sign
    M = model.mass_matrix(q)
    h = model.bias_forces(q, qd)
    Mpt = M[:2, 2:]
    B = Mpt @ S
    if law == "baseline":
        return 0.0, S, thdd_p, 0.0
    M0 = model.mass_matrix(model.reference_configuration)
    thd_max = np.deg2rad(env.joint_speed_limit_deg_s)
    if weighting == "W1":
        W = M[2:, 2:]
    elif weighting == "W2":
        W = M0[2:, 2:]
    else:
        sf = np.trace(M0[2:, 2:]) / 3.0
        W = np.diag(sf * (1.0 - np.abs(thd) / thd_max) ** -2)
    sws = S @ W @ S
    t1 = gamma / env.dt / sws * (B @ pd - S @ W @ thd)
    t2 = -gamma / sws * (S @ W @ thdd_p)
    u = t1 + t2
    scale = gamma / env.dt / sws * (abs(B @ pd) + abs(S @ W @ thd)) + abs(t2)
    Bp = B / (B @ B)
    G = _G_fd(model, q, pd)
    F = {
        "gpm": None,
        "mm1": Mpt @ thdd_p + h[:2] - G @ thd / 2,
        "rpa_de": Mpt @ thdd_p,
        "rw_de": Mpt @ thdd_p + h[:2],
    }[law]
    if F is not None:
        u = u - (1 - gamma) * Bp @ F
        scale += (1 - gamma) * np.abs(Bp) @ (np.abs(Mpt @ thdd_p) + np.abs(h[:2]) + np.abs(G @ thd))
    return float(u), S, thdd_p + S * u, float(scale)


def _states(model, seed, n=8):
    rng = np.random.default_rng(seed)
    out = []
    for q, qd in random_states(model, rng, n):
        xdd = rng.uniform(-0.5, 0.5, 2)
        out.append((q, qd, xdd))
    return out


def _aligned(S_ref, S):
    """±1 that makes S_ref point along S."""
    return 1.0 if S_ref @ S >= 0 else -1.0


# ------------------------------------------------------------------ kinematics
def test_jacobian_rate_nullspace_pinv_svd(model_T, indep_T):
    rng = np.random.default_rng(30)
    for q, qd in random_states(model_T, rng, 12, sigma_min=0.05):
        th, thd = q[2:], qd[2:]
        J = model_T.robot_jacobian(th)
        Jr = indep_T.robot_jacobian(th)
        np.testing.assert_allclose(J, Jr, rtol=0, atol=1e-13)  # complex step: exact
        # J̇ reference by central differences: error ~1e-11 (conftest)
        np.testing.assert_allclose(
            model_T.robot_jacobian_rate(th, thd),
            indep_T.robot_jacobian_rate(th, thd),
            rtol=0,
            atol=1e-9,
        )
        # plain central difference of ee_relative (no complex step): truncation e²/6 ~ 2e-11
        e = 1e-5
        Jfd = np.column_stack(
            [
                (indep_T.ee_relative(th + e * d) - indep_T.ee_relative(th - e * d)) / (2 * e)
                for d in np.eye(3)
            ]
        )
        np.testing.assert_allclose(J, Jfd, rtol=0, atol=1e-9)
        S = model_T.null_space(th)
        assert np.linalg.norm(S) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(Jr @ S, 0.0, atol=1e-13)
        Sr = np.linalg.svd(Jr)[2][-1]
        np.testing.assert_allclose(abs(S @ Sr), 1.0, atol=1e-12)
        # continuity of the sign along a small motion
        assert model_T.null_space(th + 1e-3 * thd) @ S > 0.99
        np.testing.assert_allclose(
            model_T.jacobian_pinv(th), np.linalg.pinv(Jr), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            model_T.jacobian_singular_values(th),
            np.linalg.svd(Jr, compute_uv=False),
            rtol=1e-12,
            atol=1e-13,
        )


def test_pinv_near_singular_still_matches_numpy(model_T, indep_T):
    """Close to the outstretched singularity (θ2 = θ3 ≈ 0) σ_min is small but above rtol."""
    th = np.array([0.3, 1e-3, 2e-3])
    Jr = indep_T.robot_jacobian(th)
    s = np.linalg.svd(Jr, compute_uv=False)
    assert s[1] < 1e-2
    # closed-form SVD through J Jᵀ loses ~ε σ_max²/σ_min² relative accuracy in σ_min²:
    # allow 1e-8 relative on J⁺ (entries ~1/σ_min)
    np.testing.assert_allclose(
        model_T.jacobian_pinv(th), np.linalg.pinv(Jr), rtol=1e-8, atol=1e-8 / s[1]
    )
    np.testing.assert_allclose(model_T.jacobian_singular_values(th), s, rtol=1e-6)


# ------------------------------------------------------------------ null-space property (algebraic)
@pytest.mark.parametrize("weighting", WEIGHTINGS)
@pytest.mark.parametrize("law", LAWS)
def test_null_space_property(model_T, law, weighting):
    """J θ̈ = ẍ_cmd − J̇θ̇ for every law: u only moves the robot inside the null space."""
    prm, _ = _prm(model_T, law, weighting)
    for q, qd, xdd in _states(model_T, 31):
        for gamma in (0.0, 0.05, 0.5, 1.0):
            r = kernel_law(model_T, prm, q, qd, xdd, gamma, law, weighting)
            J = model_T.robot_jacobian(q[2:])
            Jdqd = model_T.robot_jacobian_rate(q[2:], qd[2:]) @ qd[2:]
            lhs = J @ r["thdd"]
            scale = (
                np.abs(xdd).max() + np.abs(Jdqd).max() + np.abs(J).max() * np.abs(r["thdd"]).max()
            )
            # rounding only: ~10 ε of the largest term
            np.testing.assert_allclose(lhs, xdd - Jdqd, rtol=0, atol=1e-13 * scale)


# ------------------------------------------------------------------ transcription of Table III
@pytest.mark.parametrize("weighting", WEIGHTINGS)
@pytest.mark.parametrize("law", LAWS)
def test_kernel_matches_numpy_transcription(model_T, indep_T, law, weighting):
    prm, env = _prm(model_T, law, weighting)
    for q, qd, xdd in _states(model_T, 32):
        for gamma in (0.0, 1e-3, 0.3, 1.0):
            r = kernel_law(model_T, prm, q, qd, xdd, gamma, law, weighting)
            sign = _aligned(np.linalg.svd(indep_T.robot_jacobian(q[2:]))[2][-1], r["S"])
            u, S, thdd, scale = numpy_law(
                model_T, indep_T, env, q, qd, xdd, gamma, law, weighting, sign
            )
            np.testing.assert_allclose(r["S"], S, atol=1e-12)
            # inputs carry FD errors ≲ 1e-10 relative (J̇, G); 1e-8 of the term scale
            assert abs(r["u"] - u) <= 1e-8 * scale + 1e-12, (r["u"], u, scale)
            np.testing.assert_allclose(
                r["thdd"], thdd, rtol=0, atol=1e-8 * (scale + np.abs(thdd).max()) + 1e-12
            )
            np.testing.assert_allclose(r["B"], model_T.mass_matrix(q)[:2, 2:] @ r["S"], rtol=1e-12)
            assert r["smin"] == pytest.approx(
                np.linalg.svd(indep_T.robot_jacobian(q[2:]), compute_uv=False)[-1], rel=1e-10
            )


@pytest.mark.parametrize("weighting", WEIGHTINGS)
@pytest.mark.parametrize("law", ACTIVE)
def test_sign_invariance_of_S_u(model_T, indep_T, law, weighting):
    """S → −S (hence B → −B) leaves S u, so θ̈, unchanged; the kernel agrees with both."""
    prm, env = _prm(model_T, law, weighting)
    for q, qd, xdd in _states(model_T, 33, n=5):
        gamma = 0.2
        up, Sp, thp, scale = numpy_law(
            model_T, indep_T, env, q, qd, xdd, gamma, law, weighting, +1.0
        )
        um, Sm, thm, _ = numpy_law(model_T, indep_T, env, q, qd, xdd, gamma, law, weighting, -1.0)
        assert um == pytest.approx(-up, rel=1e-12, abs=1e-14)
        np.testing.assert_allclose(Sp * up, Sm * um, rtol=1e-12, atol=1e-14)
        r = kernel_law(model_T, prm, q, qd, xdd, gamma, law, weighting)
        np.testing.assert_allclose(r["S"] * r["u"], Sp * up, rtol=0, atol=1e-8 * scale + 1e-12)


def test_w3_caps_ratio_above_speed_limit(model_T):
    """Documented implementation choice: |θ̇_i|/θ̇_max is capped at w3_ratio_max in W3."""
    prm, env = _prm(model_T, "gpm", "W3")
    q, qd, xdd = _states(model_T, 34, n=1)[0]
    thd_max = np.deg2rad(env.joint_speed_limit_deg_s)
    qd_a = qd.copy()
    qd_a[4] = 1.5 * thd_max
    qd_b = qd.copy()
    qd_b[4] = 3.0 * thd_max
    # GPM u depends on θ̇ also outside W; compare only W through SᵀWS: equal u_gpm/γ parts need
    # equal θ̇, so check the weighting function directly
    W = np.empty((3, 3))
    M = model_T.mass_matrix(q)
    laws.weighting_matrix(prm, laws.W3, M, qd_a[2:], W)
    Wb = np.empty((3, 3))
    laws.weighting_matrix(prm, laws.W3, M, qd_b[2:], Wb)
    np.testing.assert_array_equal(W, Wb)
    sf = np.trace(model_T.mass_matrix(model_T.reference_configuration)[2:, 2:]) / 3
    assert W[0, 0] == pytest.approx(sf / (1 - abs(qd[2]) / thd_max) ** 2, rel=1e-12)
    assert W[2, 2] == pytest.approx(sf / (1 - env.w3_ratio_max) ** 2, rel=1e-12)


# ------------------------------------------------------------------ relations between the laws
def test_all_laws_coincide_at_gamma_one(model_T):
    for weighting in WEIGHTINGS:
        prm, _ = _prm(model_T, "gpm", weighting)
        for q, qd, xdd in _states(model_T, 35):
            us = [kernel_law(model_T, prm, q, qd, xdd, 1.0, law, weighting)["u"] for law in ACTIVE]
            assert np.ptp(us) <= 1e-12 * max(1.0, abs(us[0]))
            assert abs(us[0]) > 1e-6  # non-trivial


def test_gpm_u_proportional_to_gamma_and_vanishes(model_T):
    prm, _ = _prm(model_T)
    for weighting in WEIGHTINGS:
        for q, qd, xdd in _states(model_T, 36):
            u = {
                g: kernel_law(model_T, prm, q, qd, xdd, g, "gpm", weighting)["u"]
                for g in (0.0, 1e-8, 1e-4, 1e-2, 0.5)
            }
            assert u[0.0] == 0.0
            slope = u[0.5] / 0.5
            assert abs(slope) > 1e-6
            for g in (1e-8, 1e-4, 1e-2):
                assert u[g] / g == pytest.approx(slope, rel=1e-9)
            # and θ̈ → baseline
            base = kernel_law(model_T, prm, q, qd, xdd, 0.0, "baseline", weighting)["thdd"]
            np.testing.assert_allclose(
                kernel_law(model_T, prm, q, qd, xdd, 1e-8, "gpm", weighting)["thdd"],
                base,
                rtol=0,
                atol=2e-8 * abs(slope) + 1e-14,
            )


def _Bplus(model, q):
    B = model.mass_matrix(q)[:2, 2:] @ model.null_space(q[2:])
    return B / (B @ B)


@pytest.mark.parametrize("gamma", [0.0, 0.05, 0.7])
def test_mm1_minus_rwde_is_half_G_term(model_T, gamma):
    """u_MM1 − u_RW-DE = (1−γ) B⁺ (G θ̇ / 2) with G = model.inertia_sensitivity, B = M_pθ S."""
    prm, _ = _prm(model_T)
    for q, qd, xdd in _states(model_T, 37):
        d = (
            kernel_law(model_T, prm, q, qd, xdd, gamma, "mm1", "W1")["u"]
            - kernel_law(model_T, prm, q, qd, xdd, gamma, "rw_de", "W1")["u"]
        )
        G = model_T.inertia_sensitivity(q, qd[:2])
        expect = (1 - gamma) * _Bplus(model_T, q) @ (G @ qd[2:] / 2)
        assert abs(expect) > 0 or gamma == 1
        u_scale = abs(kernel_law(model_T, prm, q, qd, xdd, gamma, "rw_de", "W1")["u"]) + abs(expect)
        assert d == pytest.approx(expect, rel=1e-9, abs=1e-12 * u_scale)


@pytest.mark.parametrize("gamma", [0.0, 0.05, 0.7])
def test_rwde_minus_rpade_is_h_term(model_T, gamma):
    """u_RW-DE − u_RPA-DE = −(1−γ) B⁺ h_p."""
    prm, _ = _prm(model_T)
    for q, qd, xdd in _states(model_T, 38):
        d = (
            kernel_law(model_T, prm, q, qd, xdd, gamma, "rw_de", "W2")["u"]
            - kernel_law(model_T, prm, q, qd, xdd, gamma, "rpa_de", "W2")["u"]
        )
        expect = -(1 - gamma) * _Bplus(model_T, q) @ model_T.bias_forces(q, qd)[:2]
        u_scale = abs(kernel_law(model_T, prm, q, qd, xdd, gamma, "rpa_de", "W2")["u"]) + abs(
            expect
        )
        assert d == pytest.approx(expect, rel=1e-9, abs=1e-12 * u_scale)


def test_baseline_is_minimum_norm_solution(model_T, indep_T):
    prm, _ = _prm(model_T, "baseline")
    for q, qd, xdd in _states(model_T, 39):
        r = kernel_law(model_T, prm, q, qd, xdd, 0.3, "baseline", "W1")
        assert r["u"] == 0.0
        J = indep_T.robot_jacobian(q[2:])
        rhs = xdd - indep_T.robot_jacobian_rate(q[2:], qd[2:]) @ qd[2:]
        lst = np.linalg.lstsq(J, rhs, rcond=None)[0]
        tol = 1e-9 * (np.abs(lst).max() + 1.0)  # J̇ by FD (~1e-11) amplified by 1/σ_min ≲ 7
        np.testing.assert_allclose(r["thdd"], np.linalg.pinv(J) @ rhs, rtol=0, atol=tol)
        np.testing.assert_allclose(r["thdd"], lst, rtol=0, atol=tol)
        # minimum norm: orthogonal to the null space
        assert abs(r["thdd"] @ r["S"]) <= 1e-12 * (np.abs(r["thdd"]).max() + 1.0)


# ------------------------------------------------------------------ episode-level properties
def _relative_path(model, law, dt, gamma=0.5, extra=1.0):
    env = env_config(law=law, weighting="W1", dt=dt)
    man = named_maneuver("T")
    prm = simulator.episode_params(model, man, env)
    x = np.concatenate([model.reference_configuration, np.zeros(5)])
    n = int(round((man.T_m + extra) / dt))
    every = int(round(0.01 / dt))
    diag = np.zeros(N_DIAG)
    path = [model.ee_position_relative(x[2:5])]
    for k in range(n):
        st = simulator.step(
            prm, x, k, gamma, np.deg2rad(env.hard_speed_limit_deg_s), env.sigma_min_tol, diag
        )
        assert st == simulator.OK, (law, dt, k, st)
        if (k + 1) % every == 0:
            path.append(model.ee_position_relative(x[2:5]))
    return np.array(path)


def test_relative_path_independent_of_law_up_to_zero_order_hold(model_T):
    """Continuous-time null-space property: the relative EE path does not depend on u. With θ̈
    held over Δt the laws differ by O(Δt): the spread must fall ≳ 2x (O(Δt) predicts 4x) from
    Δt = 0.01 to 0.0025, and stay small compared with the 0.79 m maneuver."""
    spread = {}
    for dt in (0.01, 0.0025):
        paths = {law: _relative_path(model_T, law, dt) for law in LAWS}
        spread[dt] = max(np.abs(paths[law] - paths["baseline"]).max() for law in ACTIVE)
    print(
        f"\nmax relative-path difference between laws: Δt=0.01: {spread[0.01]:.3e} m, "
        f"Δt=0.0025: {spread[0.0025]:.3e} m, ratio {spread[0.01] / spread[0.0025]:.2f}"
    )
    assert spread[0.01] / spread[0.0025] >= 2.0
    assert spread[0.01] < 0.05 * np.linalg.norm(named_maneuver("T").d_m)


def _still_run(model, law, weighting, gamma, T=5.0):
    """No commanded motion (d_m = 0); the base released from nominal with ṗ = (0.01, −0.01)."""
    man = ManeuverConfig(name="still", payload_mass=PAYLOAD_T, d_m=(0.0, 0.0), T_m=3.0)
    env = env_config(law=law, weighting=weighting)
    prm = simulator.episode_params(model, man, env)
    x = np.concatenate([model.reference_configuration, np.zeros(5)])
    x[5:7] = [0.01, -0.01]
    e0 = model.base_energy(x[:5], x[5:])
    n = int(round(T / env.dt))
    hist = np.zeros((n, N_DIAG))
    k, st = simulator.run_episode(
        prm, x, n, gamma, np.deg2rad(env.hard_speed_limit_deg_s), env.sigma_min_tol, hist
    )
    assert (k, st) == (n, simulator.OK)
    return hist[:, D_EF] / e0, x


@pytest.mark.parametrize("gamma", [0.05, 0.5])
@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_gpm_dissipates_base_vibration(model_T, model_undamped, weighting, gamma):
    """The baseline keeps the robot locked (θ̈_p = J⁺(0 − J̇·0) = 0), so only D acts on the base;
    GPM with γ > 0 moves in the null space and must take energy out of the base faster.

    Margin: the two runs differ only in the law; their numerical noise is the RK4 energy error,
    ≲ 5e-9 relative over 5 s (test_energy). W3 weights the null-space motion by
    sf = trace(M_θθ(θ0))/3, which the payload makes large, so its effect is small (~0.1 %):
    demand a relative reduction > 1e-4 (≫ noise) for every weighting."""
    # damped model (2 %): E_f(end) and the mean of E_f lower with GPM
    ef_b, xb = _still_run(model_T, "baseline", weighting, gamma)
    np.testing.assert_array_equal(xb[7:], 0.0)  # robot stayed locked
    ef_g, _ = _still_run(model_T, "gpm", weighting, gamma)
    # undamped model: the baseline conserves E_f, GPM must reduce it
    ef_b0, _ = _still_run(model_undamped, "baseline", weighting, gamma)
    ef_g0, _ = _still_run(model_undamped, "gpm", weighting, gamma)
    print(
        f"\n{weighting} γ={gamma}: E_f(5 s)/E_f(0) damped: baseline {ef_b[-1]:.5f}, GPM {ef_g[-1]:.5f}; "
        f"undamped: baseline {ef_b0[-1]:.8f}, GPM {ef_g0[-1]:.5f}"
    )
    assert ef_g[-1] < (1 - 1e-4) * ef_b[-1]
    assert ef_g.mean() < (1 - 1e-4) * ef_b.mean()
    assert np.abs(ef_b0 - 1.0).max() < 1e-8
    assert ef_g0[-1] < 1 - 1e-4
    if weighting != "W3":
        assert ef_g0[-1] < 0.95  # the mass-matrix weightings dissipate several percent in 5 s
