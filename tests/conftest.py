"""Shared fixtures of the physics tests: models and an INDEPENDENT reference of the chain.

The reference (:class:`IndependentChain`) is written from the physical description only (§5,
Table II and the model config): planar forward kinematics of every body, its centre of mass at
``com_fraction · L`` of its link, inertia about that centre, the payload a point mass at the tip
of link 5. It never reads the implementation's packed parameters (``mu``, ``prm``), so a test
comparing the two checks the physics, not the code against itself.

Derivatives in the reference are taken numerically:
- Jacobians of the body positions by the complex step, J = Im f(q + i h e_k) / h with
  h = 1e-30: exact to rounding (no subtractive cancellation), since the FK is analytic in q;
- derivatives of the mass matrix by a 5-point central difference (truncation O(e⁴), see
  :meth:`IndependentChain.dM`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flexbase_env.config import V0_ENV_SETTINGS, ModelConfig, load_env_config, load_model_config
from flexbase_env.model import FlexBaseModel

PAYLOAD_T = 1133.98  # kg, 2500 lb (trajectory T)
CSTEP = 1e-30  # complex-step size


def model_config(
    com_fraction: float | None = None, gravity=None, damping_ratio: float | None = None
) -> ModelConfig:
    """Table II config with optional overrides (built as a custom ModelConfig)."""
    cfg = load_model_config()
    kw = {}
    if com_fraction is not None:
        kw["links"] = tuple(dataclasses.replace(lk, com_fraction=com_fraction) for lk in cfg.links)
    if gravity is not None:
        kw["gravity"] = tuple(float(g) for g in gravity)
    if damping_ratio is not None:
        kw["damping_ratio"] = float(damping_ratio)
    return dataclasses.replace(cfg, **kw)


def env_config(**kw):
    """EnvConfig with FlexBase-v0's settings (B⁺ = Bᵀ/BᵀB, Δt of the law = dt, 4 RK4 sub-steps;
    ``V0_ENV_SETTINGS``) and keyword overrides: the kernel tests below transcribe the laws and
    the sampling in that form (Δt = dt, joint B⁺). The modal metric and ``control_dt`` have
    their own tests against hand-derived cases and identities (test_fidelity.py)."""
    return load_env_config(None, V0_ENV_SETTINGS, **kw)


class IndependentChain:
    """Kinetic/potential energy of the 5-link chain from first principles (see module doc)."""

    def __init__(self, config: ModelConfig, payload_mass: float):
        self.L = np.array([lk.length for lk in config.links], float)
        self.m = np.array([lk.mass for lk in config.links], float)
        self.I = np.array([lk.inertia for lk in config.links], float)
        self.c = np.array([lk.com_fraction for lk in config.links], float)
        self.mp = float(payload_mass)
        self.K = np.diag(np.array(config.stiffness, float))
        self.q_nom = np.deg2rad(np.array(config.base_nominal_deg, float))

    # ---------------------------------------------------------------- kinematics
    def points(self, q):
        """COM positions of links 1..5 and the payload (tip), shape (6, 2); works for complex q.
        Joint 1 is at the inertial origin; link i points along φ_i = q_1 + … + q_i."""
        q = np.asarray(q)
        phi = np.cumsum(q)
        joint = np.zeros(2, dtype=q.dtype)
        out = []
        for i in range(5):
            e = np.array([np.cos(phi[i]), np.sin(phi[i])])
            out.append(joint + self.c[i] * self.L[i] * e)
            joint = joint + self.L[i] * e
        out.append(joint)
        return np.array(out)

    def masses(self):
        return np.concatenate([self.m, [self.mp]])

    def point_jacobians(self, q):
        """∂(COM position)/∂q for each body, shape (6, 2, 5), by the complex step."""
        q = np.asarray(q, float)
        Jc = np.empty((6, 2, 5))
        for k in range(5):
            dq = q.astype(complex)
            dq[k] += 1j * CSTEP
            Jc[:, :, k] = self.points(dq).imag / CSTEP
        return Jc

    @staticmethod
    def omega_rows():
        """Angular velocity of link i = Σ_{j ≤ i} q̇_j: row i of a lower-triangular ones matrix."""
        return np.tril(np.ones((5, 5)))

    def kinetic_energy(self, q, qd):
        """T = Σ ½ m_i |v_i|² + ½ I_i ω_i² (payload: point mass, no rotational inertia)."""
        qd = np.asarray(qd, float)
        Jc = self.point_jacobians(q)
        v = Jc @ qd  # (6, 2)
        w = self.omega_rows() @ qd
        return 0.5 * float(np.sum(self.masses() * np.sum(v * v, axis=1))) + 0.5 * float(
            self.I @ (w * w)
        )

    def mass_matrix(self, q):
        """Hessian of T in q̇ (T is exactly quadratic in q̇, so polarization is exact)."""
        E = np.eye(5)
        M = np.empty((5, 5))
        Tk = [self.kinetic_energy(q, E[k]) for k in range(5)]
        for j in range(5):
            M[j, j] = 2.0 * Tk[j]
            for k in range(j + 1, 5):
                M[j, k] = M[k, j] = self.kinetic_energy(q, E[j] + E[k]) - Tk[j] - Tk[k]
        return M

    def dM(self, q, k, e=1e-3):
        """∂M/∂q_k by the 5-point central difference of :meth:`mass_matrix`.

        Every q-derivative of an entry μ_ab cos(φ_a − φ_b) has a factor of magnitude ≤ 1, so
        |M⁽⁵⁾| ≲ ‖μ‖ ~ ‖M‖: truncation e⁴/30·‖M‖ ≈ 3e-14‖M‖, rounding ≈ 1.5 ε‖M‖/e ≈ 3e-13‖M‖
        at e = 1e-3. Tests allow 1e-9‖M‖ (≥ 1000x margin)."""
        q = np.asarray(q, float)
        d = np.zeros(5)
        d[k] = e
        f = self.mass_matrix
        return (f(q - 2 * d) - 8 * f(q - d) + 8 * f(q + d) - f(q + 2 * d)) / (12 * e)

    def mdot(self, q, qd):
        return sum(self.dM(q, k) * qd[k] for k in range(5))

    def coriolis(self, q, qd):
        """Lagrange: h = Ṁ q̇ − ∂T/∂q, ∂T/∂q_k = ½ q̇ᵀ (∂M/∂q_k) q̇."""
        qd = np.asarray(qd, float)
        dMs = [self.dM(q, k) for k in range(5)]
        Md = sum(dMs[k] * qd[k] for k in range(5))
        dTdq = np.array([0.5 * qd @ dMs[k] @ qd for k in range(5)])
        return Md @ qd - dTdq

    # ---------------------------------------------------------------- potential
    def gravity_potential(self, q, g):
        """V = −Σ m_i g·r_i (works for complex q)."""
        P = self.points(q)
        return -np.sum(self.masses()[:, None] * P * np.asarray(g, float)[None, :])

    def gravity_gradient(self, q, g):
        """∂V/∂q by the complex step (exact to rounding)."""
        q = np.asarray(q, float)
        out = np.empty(5)
        for k in range(5):
            dq = q.astype(complex)
            dq[k] += 1j * CSTEP
            out[k] = np.imag(self.gravity_potential(dq, g)) / CSTEP
        return out

    def total_energy(self, q, qd, g=(0.0, 0.0)):
        p = np.asarray(q, float)[:2] - self.q_nom
        return self.kinetic_energy(q, qd) + 0.5 * p @ self.K @ p + self.gravity_potential(q, g)

    # ---------------------------------------------------------------- robot kinematics ({X0})
    def ee_relative(self, theta):
        """End-effector in {X0} (origin at joint 3, x axis along base link 2): links 3..5."""
        theta = np.asarray(theta)
        psi = np.cumsum(theta)
        a = self.L[2:]
        return np.array([np.sum(a * np.cos(psi)), np.sum(a * np.sin(psi))])

    def robot_jacobian(self, theta):
        theta = np.asarray(theta, float)
        J = np.empty((2, 3))
        for k in range(3):
            d = theta.astype(complex)
            d[k] += 1j * CSTEP
            J[:, k] = self.ee_relative(d).imag / CSTEP
        return J

    def robot_jacobian_rate(self, theta, thetad, e=1e-5):
        """J̇ = d/ds J(θ + s θ̇) by central differences of the complex-step J. Truncation
        e²/6·|J'''|·|θ̇|³ ~ 1e-11, rounding ε·|J|/e ~ 1e-11."""
        theta = np.asarray(theta, float)
        thetad = np.asarray(thetad, float)
        return (
            self.robot_jacobian(theta + e * thetad) - self.robot_jacobian(theta - e * thetad)
        ) / (2 * e)


# -------------------------------------------------------------------- fixtures
@pytest.fixture(scope="session")
def model_T():
    """Table II model with the trajectory-T payload (2 % damping)."""
    return FlexBaseModel(payload_mass=PAYLOAD_T)


@pytest.fixture(scope="session")
def indep_T():
    return IndependentChain(load_model_config(), PAYLOAD_T)


@pytest.fixture(scope="session")
def model_com03():
    """Custom config: every COM at 0.3 L, Y payload."""
    return FlexBaseModel(model_config(com_fraction=0.3), payload_mass=453.59)


@pytest.fixture(scope="session")
def indep_com03():
    return IndependentChain(model_config(com_fraction=0.3), 453.59)


@pytest.fixture(scope="session")
def model_gravity():
    return FlexBaseModel(model_config(gravity=(0.0, -9.81)), payload_mass=PAYLOAD_T)


@pytest.fixture(scope="session")
def indep_gravity():
    return IndependentChain(model_config(gravity=(0.0, -9.81)), PAYLOAD_T)


@pytest.fixture(scope="session")
def model_undamped():
    return FlexBaseModel(model_config(damping_ratio=0.0), payload_mass=PAYLOAD_T)


def random_states(
    model, rng, n, th_spread=0.6, p_amp=2e-3, pd_amp=2e-2, thd_amp=0.8, sigma_min=0.15
):
    """n random (q, q̇) near the reference pose, with J well conditioned (σ_min(J) > sigma_min)."""
    out = []
    q0 = model.reference_configuration
    while len(out) < n:
        q = q0.copy()
        q[:2] += rng.uniform(-p_amp, p_amp, 2)
        q[2:] += rng.uniform(-th_spread, th_spread, 3)
        if np.linalg.svd(model.robot_jacobian(q[2:]), compute_uv=False)[-1] < sigma_min:
            continue
        qd = np.concatenate([rng.uniform(-pd_amp, pd_amp, 2), rng.uniform(-thd_amp, thd_amp, 3)])
        out.append((q, qd))
    return out


_REPO = __import__("pathlib").Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session", autouse=True)
def _no_bare_top_level_imports():
    """The repository's folders are installed as ``flexbase.<folder>``: importing one under its
    bare name (it works from the repository root, the current directory being on sys.path) would
    load a second copy of it and hide an import that fails for every installed user."""
    yield
    import sys

    bare = [
        name
        for name in ("evaluate", "train", "supervisors", "configs")
        if str(getattr(sys.modules.get(name), "__file__", "") or "").startswith(str(_REPO))
    ]
    assert not bare, f"imported {bare} as top-level modules: import flexbase.<name> instead"


@pytest.fixture
def spy(monkeypatch):
    """The run specs the evaluation harness actually simulates (one by one or in a batch)."""
    from flexbase.evaluate import run as R

    calls = []
    real, real_batch = R.execute, R.execute_batch

    def counting(spec, runs_dir):
        calls.append(spec)
        return real(spec, runs_dir)

    def counting_batch(specs, runs_dir):  # fixed-γ and fuzzy runs, on the batched kernel
        calls.extend(specs)
        return real_batch(specs, runs_dir)

    monkeypatch.setattr(R, "execute", counting)
    monkeypatch.setattr(R, "execute_batch", counting_batch)
    return calls
