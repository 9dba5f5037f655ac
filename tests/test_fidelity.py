"""Thesis-fidelity options of the kernel: the B⁺ metric (``wrench_metric``), the controller's
sampling period (``control_dt``) and the payload's rotational inertia (``payload_inertia``).

Each option is checked against an independent derivation: least squares posed explicitly in
mass-normalised modal coordinates (scipy's generalised eigenproblem), a hand-derived 2x2 case,
the two-link mass matrix from the kinetic energy, n steps of a finer env, and the kinetic-energy
Hessian of a payload that turns with the last link.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg
from conftest import PAYLOAD_T, IndependentChain, env_config, random_states
from test_laws import kernel_law

import flexbase_env  # noqa: F401  (registers FlexBase-v0)
from flexbase_env import laws, simulator
from flexbase_env import observation as O
from flexbase_env.config import ConfigError, load_model_config
from flexbase_env.dynamics import integrate
from flexbase_env.maneuver import named_maneuver
from flexbase_env.model import FlexBaseModel
from flexbase_env.params import P_WM


def _prm(model, law="rw_de", weighting="W1", **env_kw):
    return simulator.episode_params(
        model, named_maneuver("T"), env_config(law=law, weighting=weighting, **env_kw)
    )


def _modes(model, kind):
    """Mass-normalised modes Φ (ΦᵀMΦ = I) of the metric's mass matrix, from scipy."""
    M = model.modal_mass_matrix(kind)
    _w2, phi = scipy.linalg.eigh(model.stiffness_matrix, M)
    np.testing.assert_allclose(phi.T @ M @ phi, np.eye(2), atol=1e-12)
    return phi


def _cancelled_load(model, q, qd, thdd_p, law):
    """The load that B⁺ cancels: M_pθ θ̈_p (+ h_p for RW-DE); eqs. 119, 120."""
    F = model.mass_matrix(q)[:2, 2:] @ thdd_p
    if law == "rw_de":
        F = F + model.bias_forces(q, qd)[:2]
    return F


# ------------------------------------------------------------------ wrench_metric
@pytest.mark.parametrize("kind", ["structure", "coupled"])
@pytest.mark.parametrize("law", ["rw_de", "rpa_de"])
def test_modal_b_pinv_is_least_squares_in_modal_coordinates(model_T, kind, law):
    """u − u_GPM = −(1−γ) argmin_u ‖Φᵀ(B u − F)‖ ... solved by numpy's lstsq in modal coordinates."""
    prm = _prm(model_T, law, wrench_metric="modal", modal_mass=kind)
    phi = _modes(model_T, kind)
    rng = np.random.default_rng(3)
    gamma = 0.3
    for q, qd in random_states(model_T, rng, 8):
        xdd = rng.normal(size=2)
        out = kernel_law(model_T, prm, q, qd, xdd, gamma, law, "W1")
        F = _cancelled_load(model_T, q, qd, out["thdd_p"], law)
        u_ls = np.linalg.lstsq((phi.T @ out["B"])[:, None], phi.T @ F, rcond=None)[0][0]
        assert out["u"] - out["u_gpm"] == pytest.approx(-(1 - gamma) * u_ls, rel=1e-10, abs=1e-12)
        # and the joint metric is the Euclidean least squares in the joint torques
        out_j = kernel_law(model_T, _prm(model_T, law), q, qd, xdd, gamma, law, "W1")
        u_lj = np.linalg.lstsq(out_j["B"][:, None], F, rcond=None)[0][0]
        assert out_j["u"] - out_j["u_gpm"] == pytest.approx(
            -(1 - gamma) * u_lj, rel=1e-10, abs=1e-12
        )
        # the two metrics do differ here (the test could fail)
        assert abs(u_ls - u_lj) > 1e-6 * abs(u_lj)


def test_modal_b_pinv_hand_derived_case(model_T):
    """M = diag(1, 4): B⁺ = (B0, B1/4) / (B0² + B1²/4), against the Euclidean (B0, B1)/(B0² + B1²)."""
    prm = _prm(model_T, "rpa_de", wrench_metric="modal")
    prm[P_WM : P_WM + 4] = [1.0, 0.0, 0.0, 0.25]  # M⁻¹ of M = diag(1, 4)
    rng = np.random.default_rng(4)
    ((q, qd),) = random_states(model_T, rng, 1)
    xdd = np.array([0.3, -0.2])
    out = kernel_law(model_T, prm, q, qd, xdd, 0.0, "rpa_de", "W1")
    B0, B1 = out["B"]
    F0, F1 = _cancelled_load(model_T, q, qd, out["thdd_p"], "rpa_de")
    assert out["u"] == pytest.approx(-(B0 * F0 + B1 * F1 / 4) / (B0**2 + B1**2 / 4), rel=1e-12)
    assert out["bnorm"] == pytest.approx(np.sqrt(B0**2 + B1**2 / 4), rel=1e-14)
    out_j = kernel_law(model_T, _prm(model_T, "rpa_de"), q, qd, xdd, 0.0, "rpa_de", "W1")
    assert out_j["u"] == pytest.approx(-(B0 * F0 + B1 * F1) / (B0**2 + B1**2), rel=1e-12)


@pytest.mark.parametrize("kind", ["structure", "coupled"])
def test_feedback_term_is_the_same_in_modal_coordinates(model_T, kind):
    """Bᵀṗ in joint coordinates equals (ΦᵀB)ᵀ(Φ⁻¹ṗ) in modal coordinates, so u_GPM (and GPM,
    whose u is u_GPM) does not depend on the metric."""
    phi = _modes(model_T, kind)
    prm_m = _prm(model_T, "gpm", wrench_metric="modal", modal_mass=kind)
    prm_j = _prm(model_T, "gpm")
    rng = np.random.default_rng(5)
    for q, qd in random_states(model_T, rng, 6):
        xdd = rng.normal(size=2)
        om = kernel_law(model_T, prm_m, q, qd, xdd, 0.4, "gpm", "W2")
        oj = kernel_law(model_T, prm_j, q, qd, xdd, 0.4, "gpm", "W2")
        assert om["u"] == oj["u"] and om["u_gpm"] == oj["u_gpm"]
        B = model_T.control_influence(q)
        eta_d = np.linalg.solve(phi, qd[:2])  # modal velocities
        assert (phi.T @ B) @ eta_d == pytest.approx(B @ qd[:2], rel=1e-12)
        # the metric's ‖B‖ is the norm of the modal control influence ΦᵀB
        assert om["bnorm"] == pytest.approx(np.linalg.norm(phi.T @ B), rel=1e-12)
        assert oj["bnorm"] == pytest.approx(np.linalg.norm(B), rel=1e-14)


def test_b_norm_in_observation_and_info_follows_the_metric():
    env = gym.make("FlexBase-v0", maneuver="Y", wrench_metric="modal", modal_mass="coupled")
    env.reset()
    for _ in range(20):
        obs, _r, _te, _tr, info = env.step([0.05])
    mdl = env.unwrapped.model
    phi = _modes(mdl, "coupled")
    expect = np.linalg.norm(phi.T @ mdl.control_influence(info["q"]))
    assert info["B_norm"] == pytest.approx(expect, rel=1e-12)
    assert obs[O.B_NORM] == pytest.approx(expect, rel=1e-6)  # float32
    assert abs(expect - np.linalg.norm(mdl.control_influence(info["q"]))) > 1e-3 * expect


def test_structure_mass_matrix_is_the_base_without_the_robot():
    """Two-link base alone: the kinetic-energy Hessian of the independent chain with the robot
    and payload removed, at the nominal base angles."""
    cfg = load_model_config()
    mdl = FlexBaseModel(cfg, PAYLOAD_T)
    ref = IndependentChain(cfg, 0.0)
    ref.m[2:] = 0.0
    ref.I[2:] = 0.0
    M = ref.mass_matrix(mdl.reference_configuration)[:2, :2]
    np.testing.assert_allclose(mdl.modal_mass_matrix("structure"), M, rtol=1e-12)
    np.testing.assert_allclose(
        mdl.modal_mass_matrix("coupled"),
        mdl.mass_matrix(mdl.reference_configuration)[:2, :2],
        rtol=0,
    )
    with pytest.raises(ConfigError, match="modal_mass"):
        mdl.modal_mass_matrix("robot")


def test_wrench_metric_config_errors():
    with pytest.raises(ConfigError, match="wrench_metric"):
        env_config(wrench_metric="euclid")
    with pytest.raises(ConfigError, match="modal_mass"):
        env_config(modal_mass="free")


# ------------------------------------------------------------------ control_dt
def _episode(env, gamma, n):
    env.reset()
    rows = []
    for _ in range(n):
        obs, r, te, tr, info = env.step([gamma])
        rows.append((obs, info))
        if te or tr:
            break
    return rows


def test_one_control_period_per_step_is_law_then_held_integration():
    """control_dt = dt (n = 1) and the default (null) are bit-identical, and equal the law
    evaluated at the sample and its θ̈ held over dt (composed here from the building blocks)."""
    a = gym.make("FlexBase-v0", maneuver="T", law="mm1", weighting="W3")
    b = gym.make("FlexBase-v0", maneuver="T", law="mm1", weighting="W3", control_dt=0.01)
    ra, rb = _episode(a, 0.05, 50), _episode(b, 0.05, 50)
    for (oa, ia), (ob, ib) in zip(ra, rb, strict=True):
        assert np.array_equal(oa, ob) and np.array_equal(ia["q"], ib["q"])
        assert np.array_equal(ia["qd"], ib["qd"]) and ia["tau_sq"] == ib["tau_sq"]
    env = a.unwrapped
    prm = env.prm
    x = np.concatenate([env.model.reference_configuration, np.zeros(5)])
    for k, (_obs, info) in enumerate(ra):
        q, qd = x[:5].copy(), x[5:].copy()
        xdd = np.empty(2)
        simulator.command(prm, k * 0.01, xdd)
        out = np.zeros(laws.N_LAW_OUT)
        laws.redundancy_law(
            prm,
            q,
            qd,
            env.model.mass_matrix(q),
            env.model.bias_forces(q, qd),
            xdd,
            0.05,
            laws.MM1,
            laws.W3,
            out,
        )
        integrate(prm, x, out[laws.L_THDD : laws.L_THDD + 3].copy(), 0.01, 4)
        assert np.array_equal(x[:5], info["q"]) and np.array_equal(x[5:], info["qd"])


@pytest.mark.parametrize("law,weighting", [("rw_de", "W1"), ("gpm", "W3")])
def test_env_step_equals_n_control_steps(law, weighting):
    """dt = 5·control_dt: each env step equals 5 steps of an env whose dt is control_dt, under
    the same γ (state, observation, end-of-step readings; τᵀτ averaged, peak |θ̇| maximised).
    The observed E_f ratio is excluded: its baseline mean is sampled at each env's own dt."""
    n = 5
    coarse = gym.make(
        "FlexBase-v0", maneuver="Y", law=law, weighting=weighting, dt=0.01, control_dt=0.002
    )
    fine = gym.make("FlexBase-v0", maneuver="Y", law=law, weighting=weighting, dt=0.002)
    assert coarse.unwrapped.n_steps * n == fine.unwrapped.n_steps
    coarse.reset()
    fine.reset()
    gammas = np.random.default_rng(0).uniform(0.0, 0.2, 80)
    for g in gammas:
        oc, _r, tec, _tr, ic = coarse.step([g])
        tau_sq, peak = [], []
        for _ in range(n):
            of, _r, tef, _tr, i_f = fine.step([g])
            tau_sq.append(i_f["tau_sq"])
            peak.append(i_f["thetad_peak"])
        np.testing.assert_allclose(ic["q"], i_f["q"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(ic["qd"], i_f["qd"], rtol=0, atol=1e-12)
        keep = np.arange(O.OBS_DIM) != O.BASE_ENERGY  # E_f / baseline mean: baselines sampled apart
        np.testing.assert_allclose(oc[keep], of[keep], rtol=1e-12, atol=1e-12)
        assert ic["t"] == pytest.approx(i_f["t"], abs=1e-12)
        for key in ("base_energy", "tracking_error", "B_norm", "u"):
            assert ic[key] == pytest.approx(i_f[key], rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(ic["tau"], i_f["tau"], rtol=1e-12, atol=1e-9)
        assert ic["tau_sq"] == pytest.approx(np.mean(tau_sq), rel=1e-12)
        assert ic["thetad_peak"] == pytest.approx(max(peak), rel=1e-12)
        assert tec == tef
        if tec:
            break
    # the gain γ/Δt uses control_dt: the same env with the law sampled every dt differs
    slow = gym.make("FlexBase-v0", maneuver="Y", law=law, weighting=weighting, dt=0.01)
    rs = _episode(slow, 0.1, 30)
    coarse.reset()
    for _ in range(30):
        oc, *_ = coarse.step([0.1])
    assert not np.allclose(rs[-1][0], oc, rtol=1e-6)


@pytest.mark.parametrize("bad", [0.003, 0.02, 0.0, -1e-3])
def test_control_dt_must_divide_dt(bad):
    with pytest.raises(ConfigError, match="control_dt"):
        env_config(dt=0.01, control_dt=bad)


# ------------------------------------------------------------------ payload_inertia
class _ChainWithPayloadInertia(IndependentChain):
    """The independent chain plus a payload of inertia I_p about the tip, turning with link 5."""

    def __init__(self, config, payload_mass, payload_inertia):
        super().__init__(config, payload_mass)
        self.Ip = payload_inertia

    def kinetic_energy(self, q, qd):
        w5 = float(np.sum(qd))  # the payload's angular velocity = φ̇_5
        return super().kinetic_energy(q, qd) + 0.5 * self.Ip * w5 * w5


def test_payload_inertia_matches_kinetic_energy_hessian():
    cfg = load_model_config()
    Ip = PAYLOAD_T / 6.0  # a 1 m cube of the T payload about its centre
    mdl = FlexBaseModel(cfg, PAYLOAD_T, payload_inertia=Ip)
    ref = _ChainWithPayloadInertia(cfg, PAYLOAD_T, Ip)
    rng = np.random.default_rng(7)
    for q, _qd in random_states(mdl, rng, 5):
        M = ref.mass_matrix(q)
        np.testing.assert_allclose(mdl.mass_matrix(q), M, rtol=0, atol=1e-10 * np.abs(M).max())
    # hand-derived: the payload adds ½ I_p (Σ q̇)², i.e. I_p in every entry of M
    m0 = FlexBaseModel(cfg, PAYLOAD_T)
    q0 = mdl.reference_configuration
    np.testing.assert_allclose(
        mdl.mass_matrix(q0) - m0.mass_matrix(q0), Ip * np.ones((5, 5)), rtol=1e-12, atol=1e-9
    )


def test_payload_inertia_enters_the_env_through_the_maneuver():
    man = dataclasses.replace(named_maneuver("T"), payload_inertia=PAYLOAD_T / 6.0)
    a = gym.make("FlexBase-v0", maneuver=man)
    b = gym.make("FlexBase-v0", maneuver="T")
    ra, rb = _episode(a, 1.0, 100), _episode(b, 1.0, 100)
    assert a.unwrapped.model.payload_inertia == PAYLOAD_T / 6.0
    assert not np.allclose(ra[-1][1]["tau"], rb[-1][1]["tau"], rtol=1e-3)
    with pytest.raises(ConfigError, match="payload_inertia"):
        gym.make(
            "FlexBase-v0", maneuver={"payload_mass": 1.0, "d_m": [0.1, 0.0], "payload_inertia": -1}
        )
    with pytest.raises(ConfigError, match="payload_inertia"):
        FlexBaseModel(None, 1.0, payload_inertia=float("nan"))
