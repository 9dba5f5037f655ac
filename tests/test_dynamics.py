"""Rigid-body terms M, h, g, ∂M/∂q and G against an independent Lagrangian reference.

The reference (conftest.IndependentChain) builds T from the forward kinematics of every body,
so a wrong COM offset, a missing payload, a wrong inertia or a sign error in a trig identity of
the implementation shows up here. Tolerances: M by the reference is exact to rounding (complex-
step Jacobians) → 1e-11·‖M‖; ∂M/∂q by a 5-point difference (≲ 3e-13·‖M‖, see conftest) →
1e-9·‖M‖; FD of the *model's* M with a 2-point difference, e = 1e-5: truncation e²/6·‖M‖ ~ 2e-11,
rounding ε‖M‖/e ~ 2e-11 → 1e-8·‖M‖.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_states

N_STATES = 12


@pytest.fixture(params=["T_payload", "com0.3"])
def pair(request, model_T, indep_T, model_com03, indep_com03):
    return (model_T, indep_T) if request.param == "T_payload" else (model_com03, indep_com03)


def _states(model, seed, n=N_STATES, **kw):
    return random_states(model, np.random.default_rng(seed), n, th_spread=2.5, p_amp=0.5, **kw)


# ------------------------------------------------------------------ mass matrix
def test_mass_matrix_symmetric_positive_definite(pair):
    model, _ = pair
    for q, _qd in _states(model, 1, sigma_min=0.0):
        M = model.mass_matrix(q)
        assert np.allclose(M, M.T, rtol=0, atol=1e-12 * np.abs(M).max())
        ev = np.linalg.eigvalsh(0.5 * (M + M.T))
        assert ev.min() > 0.0


def test_mass_matrix_equals_hessian_of_independent_kinetic_energy(pair):
    model, ref = pair
    for q, _qd in _states(model, 2, sigma_min=0.0):
        M = model.mass_matrix(q)
        Mr = ref.mass_matrix(q)
        # complex-step reference exact to rounding: ~1e-15 relative, sums of ~10 terms
        np.testing.assert_allclose(M, Mr, rtol=0, atol=1e-11 * np.abs(Mr).max())


def test_kinetic_energy_matches_independent(pair):
    model, ref = pair
    for q, qd in _states(model, 3):
        assert model.kinetic_energy(q, qd) == pytest.approx(ref.kinetic_energy(q, qd), rel=1e-11)


def test_com_fraction_changes_mass_matrix(model_T, model_com03, indep_com03):
    """Sanity that the com_fraction really enters (guards a test that could never fail)."""
    q = model_T.reference_configuration
    assert not np.allclose(model_com03.mass_matrix(q), model_T.mass_matrix(q), rtol=1e-3)
    np.testing.assert_allclose(
        model_com03.mass_matrix(q),
        indep_com03.mass_matrix(q),
        rtol=0,
        atol=1e-11 * np.abs(indep_com03.mass_matrix(q)).max(),
    )


# ------------------------------------------------------------------ Coriolis / centrifugal
def test_bias_forces_equal_lagrangian_from_independent_T(pair):
    model, ref = pair
    for q, qd in _states(model, 4):
        h = model.bias_forces(q, qd)
        hr = ref.coriolis(q, qd)
        scale = np.abs(ref.mass_matrix(q)).max() * float(qd @ qd)
        # ∂M/∂q error ≲ 3e-13‖M‖ (conftest) times |q̇|² → 1e-9 is ≥ 1000x margin
        np.testing.assert_allclose(h, hr, rtol=0, atol=1e-9 * scale)


def test_bias_forces_quadratic_in_velocity(pair):
    model, _ = pair
    for q, qd in _states(model, 5, n=4):
        h1 = model.bias_forces(q, qd)
        np.testing.assert_allclose(
            model.bias_forces(q, 3.0 * qd), 9.0 * h1, rtol=1e-12, atol=1e-12 * np.abs(h1).max()
        )
        assert np.all(model.bias_forces(q, np.zeros(5)) == 0.0)


def _mdot_fd(model, q, qd, e=1e-5):
    """Ṁ = d/ds M(q + s q̇) by a central difference of the model's M (see module doc)."""
    return (model.mass_matrix(q + e * qd) - model.mass_matrix(q - e * qd)) / (2 * e)


def test_skew_symmetry_identity_qdT_h_equals_half_qdT_Mdot_qd(pair):
    """For h = C q̇ with Christoffel C, q̇ᵀ(Ṁ − 2C)q̇ = 0, i.e. q̇ᵀh = ½ q̇ᵀṀq̇."""
    model, ref = pair
    for q, qd in _states(model, 6):
        lhs = float(qd @ model.bias_forces(q, qd))
        Md = _mdot_fd(model, q, qd)
        rhs = 0.5 * float(qd @ Md @ qd)
        scale = np.abs(model.mass_matrix(q)).max() * float(qd @ qd) * np.abs(qd).max()
        assert abs(lhs - rhs) <= 1e-8 * scale, (lhs, rhs)
        # and against the reference Ṁ
        rhs_r = 0.5 * float(qd @ ref.mdot(q, qd) @ qd)
        assert abs(lhs - rhs_r) <= 1e-9 * scale, (lhs, rhs_r)


def test_mass_matrix_derivative_against_independent_fd(pair):
    model, ref = pair
    for q, _qd in _states(model, 7, n=5):
        scale = np.abs(ref.mass_matrix(q)).max()
        for k in range(5):
            np.testing.assert_allclose(
                model.mass_matrix_derivative(q, k), ref.dM(q, k), rtol=0, atol=1e-9 * scale
            )


def test_mass_matrix_derivative_against_fd_of_model(model_T):
    for q, _qd in _states(model_T, 8, n=5):
        scale = np.abs(model_T.mass_matrix(q)).max()
        for k in range(5):
            d = np.zeros(5)
            d[k] = 1e-5
            fd = (model_T.mass_matrix(q + d) - model_T.mass_matrix(q - d)) / 2e-5
            np.testing.assert_allclose(
                model_T.mass_matrix_derivative(q, k), fd, rtol=0, atol=1e-8 * scale
            )


def test_mass_matrix_derivative_rejects_bad_index(model_T):
    with pytest.raises(ValueError):
        model_T.mass_matrix_derivative(model_T.reference_configuration, 5)


def test_inertia_sensitivity_G_columns(pair):
    """G (eq. 75): column j = (∂M_pp/∂θ_j) ṗ, reference from the independent ∂M/∂q."""
    model, ref = pair
    for q, qd in _states(model, 9, n=6):
        G = model.inertia_sensitivity(q, qd[:2])
        Gr = np.column_stack([ref.dM(q, 2 + j)[:2, :2] @ qd[:2] for j in range(3)])
        scale = np.abs(ref.mass_matrix(q)).max() * np.abs(qd[:2]).max()
        np.testing.assert_allclose(G, Gr, rtol=0, atol=1e-9 * scale)


# ------------------------------------------------------------------ gravity
def test_gravity_forces_are_gradient_of_independent_potential(model_gravity, indep_gravity):
    g = (0.0, -9.81)
    for q, _qd in _states(model_gravity, 10, sigma_min=0.0):
        gf = model_gravity.gravity_forces(q)
        ref = indep_gravity.gravity_gradient(q, g)
        # complex-step gradient: exact to rounding
        np.testing.assert_allclose(gf, ref, rtol=0, atol=1e-11 * np.abs(ref).max())
        # also a plain central difference of V (independent of the complex step);
        # truncation e²/6 |V'''| ~ 1e-12 |V|, rounding ε|V|/e
        e = 1e-5
        fd = np.array(
            [
                (
                    indep_gravity.gravity_potential(q + e * d, g)
                    - indep_gravity.gravity_potential(q - e * d, g)
                )
                / (2 * e)
                for d in np.eye(5)
            ]
        )
        np.testing.assert_allclose(gf, fd, rtol=0, atol=1e-7 * np.abs(ref).max())


def test_gravity_potential_in_model_energy(model_gravity, indep_gravity):
    """model.potential_energy = ½pᵀKp + V_gravity (same zero: joint 1 at the origin)."""
    g = (0.0, -9.81)
    for q, _qd in _states(model_gravity, 11, n=5, sigma_min=0.0):
        p = model_gravity.base_deflection(q)
        ref = 0.5 * p @ model_gravity.stiffness_matrix @ p + indep_gravity.gravity_potential(q, g)
        assert model_gravity.potential_energy(q) == pytest.approx(ref, rel=1e-12, abs=1e-9)


def test_default_model_has_no_gravity(model_T):
    q = model_T.reference_configuration + 0.3
    assert np.all(model_T.gravity_forces(q) == 0.0)


# ------------------------------------------------------------------ kinematics of the chain
def test_joint_positions_and_robot_base_frame(model_com03, indep_com03):
    """Inertial joint positions from the independent FK (COMs at 0.3 L → joints by / 0.3)."""
    rng = np.random.default_rng(12)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 5)
        P = model_com03.joint_positions(q)
        phi = np.cumsum(q)
        joints = np.vstack(
            [
                [0.0, 0.0],
                np.cumsum(
                    indep_com03.L[:, None] * np.column_stack([np.cos(phi), np.sin(phi)]), axis=0
                ),
            ]
        )
        np.testing.assert_allclose(P, joints, atol=1e-12)
        np.testing.assert_allclose(
            model_com03.ee_position_inertial(q), indep_com03.points(q)[-1], atol=1e-12
        )
        origin, ang = model_com03.robot_base_frame(q)
        np.testing.assert_allclose(origin, joints[2], atol=1e-12)
        # EE inertial = origin + R(ang) · x_rel
        R = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        np.testing.assert_allclose(
            joints[2] + R @ indep_com03.ee_relative(q[2:]), joints[5], atol=1e-12
        )
        np.testing.assert_allclose(
            model_com03.ee_position_relative(q[2:]), indep_com03.ee_relative(q[2:]), atol=1e-12
        )
