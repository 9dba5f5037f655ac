"""Energy conservation, power balance, natural frequencies and modal damping.

References are physical laws, not the implementation: a conservative system keeps
E_tot = ½q̇ᵀMq̇ + ½pᵀKp (+ V_g) constant; along any motion dE_tot/dt = τᵀθ̇ − ṗᵀDṗ; the
linearised base with the robot locked oscillates at the roots of det(K − ω²M_pp) = 0 (solved
here in closed form), and a single-mode free vibration with modal damping ζ decays with the
logarithmic decrement δ = 2πζ/√(1−ζ²).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PAYLOAD_T, env_config, model_config, random_states

from flexbase_env import dynamics as dyn
from flexbase_env import simulator
from flexbase_env.maneuver import named_maneuver
from flexbase_env.model import FlexBaseModel
from flexbase_env.params import D_THDD, N_DIAG


def _free_run(model, x0, T, h, record_every=1):
    """Robot locked (θ̈ = 0, θ̇(0) = 0): RK4 steps of size h with the model's integrator."""
    x = np.array(x0, float)
    n = int(round(T / h))
    out = [x.copy()]
    for k in range(n):
        dyn.integrate(model.prm, x, np.zeros(3), h, 1)
        if (k + 1) % record_every == 0:
            out.append(x.copy())
    return np.array(out)


def _rk4_energy_loss_bound(omega_max, h, n_steps):
    """Classical RK4 on ẍ = −ω²x: |R(iωh)|² = 1 − (ωh)⁶/72 + O((ωh)⁸) per step, so the relative
    energy loss after n steps is at most n (ωh)⁶/72 (all the energy in the fastest mode)."""
    return n_steps * (omega_max * h) ** 6 / 72.0


# ------------------------------------------------------------------ conservation
@pytest.mark.parametrize("gravity", [False, True], ids=["orbit", "gravity"])
def test_free_vibration_undamped_conserves_total_energy(gravity, indep_T):
    cfg = model_config(damping_ratio=0.0, gravity=(0.0, -9.81) if gravity else None)
    model = FlexBaseModel(cfg, payload_mass=PAYLOAD_T)
    x0 = np.concatenate([model.reference_configuration, np.zeros(5)])
    x0[:2] += [1e-3, -2e-3]
    x0[5:7] = [1e-2, -5e-3]
    h, T = 0.0025, 8.0
    X = _free_run(model, x0, T, h)
    E = np.array([model.total_energy(x[:5], x[5:]) for x in X])
    # energies are computed by the model; check it against the independent reference once
    g = (0.0, -9.81) if gravity else (0.0, 0.0)
    for x in X[:: len(X) // 4]:
        assert model.total_energy(x[:5], x[5:]) == pytest.approx(
            indep_T.total_energy(x[:5], x[5:], g), rel=1e-11, abs=1e-9 * abs(E[0])
        )
    if gravity:
        # potential has an arbitrary zero: use the oscillation energy scale (max − min of KE)
        scale = max(model.kinetic_energy(x[:5], x[5:]) for x in X)
    else:
        scale = E[0]
    drift = np.max(np.abs(E - E[0])) / scale
    bound = _rk4_energy_loss_bound(model.omega.max(), h, len(X) - 1)
    print(
        f"\nfree vibration ({'gravity' if gravity else 'orbit'}): max |ΔE|/E = {drift:.3e} "
        f"over {T} s (RK4 bound {bound:.2e})"
    )
    # 2x the RK4 bound (nonlinear coupling, modes mixed) + rounding of E (~1e-13)
    assert drift <= 2.0 * bound + 1e-12
    assert np.ptp([x[0] for x in X]) > 1e-3  # it really vibrated


def test_undamped_model_has_zero_damping_matrix(model_undamped):
    assert np.all(model_undamped.damping_matrix == 0.0)


# ------------------------------------------------------------------ power balance
def _power(model, q, qd, thdd):
    tau = model.robot_torques(q, qd, thdd)
    pd = qd[:2]
    return float(tau @ qd[2:] - pd @ model.damping_matrix @ pd)


def test_pointwise_power_balance_at_random_states(model_T, model_gravity):
    """dE_tot/dt by the chain rule = q̇ᵀMq̈ + ½q̇ᵀṀq̇ + pᵀKṗ + gᵀq̇ equals τᵀθ̇ − ṗᵀDṗ, with
    q̈ = (p̈ from the model's eq. 51, θ̈ prescribed) and Ṁ by a central difference of M."""
    rng = np.random.default_rng(20)
    for model in (model_T, model_gravity):
        K = model.stiffness_matrix
        for q, qd in random_states(model, rng, 10):
            thdd = rng.uniform(-2, 2, 3)
            qdd = np.concatenate([model.base_acceleration(q, qd, thdd), thdd])
            e = 1e-5
            Md = (model.mass_matrix(q + e * qd) - model.mass_matrix(q - e * qd)) / (2 * e)
            M = model.mass_matrix(q)
            p = model.base_deflection(q)
            terms = [qd @ M @ qdd, 0.5 * qd @ Md @ qd, p @ K @ qd[:2], model.gravity_forces(q) @ qd]
            dEdt = float(sum(terms))
            P = _power(model, q, qd, thdd)
            scale = sum(abs(t) for t in terms) + abs(P)
            # Ṁ central difference: relative error ~1e-10 (truncation e², rounding ε/e)
            assert abs(dEdt - P) <= 1e-8 * scale, (dEdt, P)


def _forced_run(model, law="rw_de", gamma=0.5, nsub=8, extra=1.0):
    """T maneuver under a law: θ̈ from simulator.step (held over Δt); the state is advanced with
    nsub RK4 sub-steps per period and the power τᵀθ̇ − ṗᵀDṗ is integrated per period by
    Simpson's rule on the sub-step nodes (θ̈ jumps between periods, so each period is one smooth
    piece). Returns (E(0), E(T), ∫P dt, ∫|P| dt)."""
    env = env_config(law=law, weighting="W1")
    man = named_maneuver("T")
    prm = simulator.episode_params(model, man, env)
    x = np.concatenate([model.reference_configuration, np.zeros(5)])
    E0 = model.total_energy(x[:5], x[5:])
    dt = env.dt
    n_per = int(round((man.T_m + extra) / dt))
    hs = dt / nsub
    w = np.ones(nsub + 1)
    w[1:-1:2] = 4.0
    w[2:-1:2] = 2.0
    w *= hs / 3.0
    work = 0.0
    abs_work = 0.0
    diag = np.zeros(N_DIAG)
    hard = np.deg2rad(env.hard_speed_limit_deg_s)
    for k in range(n_per):
        xs = x.copy()
        st = simulator.step(prm, xs, k, gamma, hard, env.sigma_min_tol, diag)
        assert st == simulator.OK
        thdd = diag[D_THDD : D_THDD + 3].copy()
        P = np.empty(nsub + 1)
        for j in range(nsub + 1):
            P[j] = _power(model, x[:5], x[5:], thdd)
            if j < nsub:
                dyn.integrate(model.prm, x, thdd, hs, 1)
        work += float(w @ P)
        abs_work += float(w @ np.abs(P))
        # the model's own step lands on (nearly) the same state: same θ̈, same RK4, finer h
        np.testing.assert_allclose(x[2:5], xs[2:5], atol=1e-12)
    E1 = model.total_energy(x[:5], x[5:])
    return E0, E1, work, abs_work


def test_power_balance_along_forced_run(model_T):
    """E_tot(T) − E_tot(0) = ∫(τᵀθ̇ − ṗᵀDṗ)dt along a damped, forced T maneuver."""
    errs = {}
    for nsub in (4, 8):
        E0, E1, W, Wabs = _forced_run(model_T, nsub=nsub)
        errs[nsub] = abs((E1 - E0) - W) / Wabs
        print(
            f"\npower balance nsub={nsub}: ΔE = {E1 - E0:.6e} J, ∫P = {W:.6e} J, "
            f"∫|P| = {Wabs:.3e} J, rel err = {errs[nsub]:.3e}"
        )
    # both the RK4 state error and Simpson's quadrature are O(h⁴): the mismatch must be tiny and
    # fall with h (unless at the rounding floor ~1e-12 of ∫|P|)
    assert errs[8] < 1e-7
    assert errs[8] < errs[4] / 4.0 or errs[8] < 1e-11


# ------------------------------------------------------------------ natural frequencies
def _closed_form_omegas(M, K):
    """Roots of det(K − λM) = 0 for 2x2 M, diagonal K: a λ² + b λ + c = 0."""
    k1, k2 = K[0, 0], K[1, 1]
    a = M[0, 0] * M[1, 1] - M[0, 1] ** 2
    b = -(k1 * M[1, 1] + k2 * M[0, 0])
    c = k1 * k2
    disc = np.sqrt(b * b - 4 * a * c)
    return np.sqrt(np.sort([(-b - disc) / (2 * a), (-b + disc) / (2 * a)]))


def test_model_omega_matches_closed_form(model_T, indep_T):
    Mpp = indep_T.mass_matrix(model_T.reference_configuration)[:2, :2]
    np.testing.assert_allclose(
        model_T.omega, _closed_form_omegas(Mpp, model_T.stiffness_matrix), rtol=1e-10
    )


def _matrix_pencil_freqs(y, dt, order):
    """Frequencies (rad/s) and damping ratios of a sum of damped sinusoids (Prony/linear
    prediction, least squares on several channels)."""
    rows = []
    rhs = []
    for s in y:
        for i in range(order, len(s)):
            rows.append(s[i - order : i][::-1])
            rhs.append(s[i])
    a, *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)
    z = np.roots(np.concatenate([[1.0], -a]))
    s = np.log(z.astype(complex)) / dt
    s = s[s.imag > 0]
    order_idx = np.argsort(s.imag)
    s = s[order_idx]
    return np.abs(s), -s.real / np.abs(s)


def test_natural_frequencies_from_free_vibration(model_undamped):
    """Small deflection excites both modes; the frequencies measured from p(t) equal model.omega.

    Two estimators: (1) Hann-windowed FFT, zero-padded 16x, parabolic interpolation of the log
    peak; tolerance 0.1 of the raw bin 1/T (the interpolated Hann peak is far better than that);
    (2) Prony fit: only the RK4 phase error (ωh)⁴/120 ~ 2e-9 and the O(p²) ~ 1e-10 nonlinear
    shift separate it from ω, so 1e-6 relative."""
    model = model_undamped
    x0 = np.concatenate([model.reference_configuration, np.zeros(5)])
    x0[:2] += [1e-5, 1e-5]
    h, T = 0.0025, 40.0
    X = _free_run(model, x0, T, h, record_every=4)  # samples every 0.01 s
    dt = 4 * h
    p = X[:, :2] - model.base_nominal
    n = len(p)
    win = np.hanning(n)
    nfft = 16 * n
    freqs = np.fft.rfftfreq(nfft, dt)
    found = []
    for w_model in model.omega:
        f_model = w_model / (2 * np.pi)
        spec = sum(np.abs(np.fft.rfft(win * ch, nfft)) for ch in p.T)
        band = np.abs(freqs - f_model) < 0.2  # the two modes are 1.03 Hz apart
        i = np.flatnonzero(band)[np.argmax(spec[band])]
        la, lb, lc = np.log(spec[i - 1 : i + 2])
        delta = 0.5 * (la - lc) / (la - 2 * lb + lc)
        found.append(2 * np.pi * (freqs[i] + delta * (freqs[1] - freqs[0])))
    found = np.array(found)
    w_prony, _ = _matrix_pencil_freqs(p.T[:, :1000], dt, 4)
    print(f"\nomega model = {model.omega} rad/s ({model.omega / 2 / np.pi} Hz)")
    print(f"omega FFT   = {found} rad/s; Prony = {w_prony} rad/s")
    assert np.all(np.abs(found - model.omega) <= 0.1 * 2 * np.pi / T)
    np.testing.assert_allclose(w_prony, model.omega, rtol=1e-6)


def test_modal_damping_matrix_diagonalises(model_T):
    """Φᵀ M_pp Φ = I, Φᵀ K Φ = Ω², Φᵀ D Φ = diag(2ζω) at the reference configuration."""
    Phi = model_T.modes
    Mpp = model_T.mass_matrix(model_T.reference_configuration)[:2, :2]
    w = model_T.omega
    np.testing.assert_allclose(Phi.T @ Mpp @ Phi, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(
        Phi.T @ model_T.stiffness_matrix @ Phi, np.diag(w**2), rtol=0, atol=1e-10 * w.max() ** 2
    )
    np.testing.assert_allclose(
        Phi.T @ model_T.damping_matrix @ Phi, np.diag(2 * 0.02 * w), rtol=0, atol=1e-12 * w.max()
    )


@pytest.mark.parametrize("mode", [0, 1])
def test_log_decrement_of_single_mode_gives_two_percent(model_T, mode):
    """Initial deflection along one mode shape: the modal coordinate η = Φᵀ M_pp p decays with
    δ = ln(η_k / η_{k+n}) / n and ζ = δ / √(4π² + δ²) = 0.02.

    Peaks of e^{−ζωt}cos(ω_d t) are exactly one damped period apart with ratio e^{−2πζ/√(1−ζ²)},
    so the estimate is exact up to peak interpolation (parabola through 3 samples, ≥ 60 samples
    per period: relative amplitude error ~(2π/60)⁴ ≈ 1e-4 per peak, averaged over n cycles) and
    the other mode's leakage through nonlinearity (O(p) ~ 1e-5). Tolerance 2e-4 on ζ (1 %)."""
    model = model_T
    Phi = model.modes
    x0 = np.concatenate([model.reference_configuration, np.zeros(5)])
    x0[:2] += 1e-5 * Phi[:, mode] / np.abs(Phi[:, mode]).max()
    period = 2 * np.pi / model.omega[mode]
    h = period / 240.0
    n_cycles = 10
    X = _free_run(model, x0, (n_cycles + 1.5) * period, h, record_every=4)
    p = X[:, :2] - model.base_nominal
    Mpp = model.mass_matrix(model.reference_configuration)[:2, :2]
    eta = p @ (Mpp @ Phi)  # modal coordinates (columns)
    other = eta[:, 1 - mode]
    assert np.abs(other).max() < 1e-3 * np.abs(eta[:, mode]).max()  # single mode indeed
    y = eta[:, mode] * np.sign(eta[0, mode])
    idx = [i for i in range(1, len(y) - 1) if y[i] >= y[i - 1] and y[i] > y[i + 1]]
    peaks = []
    for i in [0] + idx:
        if i == 0:
            peaks.append(y[0])  # t = 0 is a maximum (released from rest)
            continue
        a, b, c = y[i - 1 : i + 2]
        peaks.append(b - 0.125 * (a - c) ** 2 / (a - 2 * b + c))
    assert len(peaks) >= n_cycles + 1
    delta = np.log(peaks[0] / peaks[n_cycles]) / n_cycles
    zeta = delta / np.sqrt(4 * np.pi**2 + delta**2)
    print(f"\nmode {mode}: ω = {model.omega[mode]:.5f} rad/s, log decrement ζ = {zeta:.6f}")
    assert zeta == pytest.approx(0.02, abs=2e-4)
