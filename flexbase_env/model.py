"""The coupled robot / flexible-base model with named accessors (the public physics API).

Coordinates are ordered q = [q_b1, q_b2, θ1, θ2, θ3] (relative joint angles, rad; SI units).
The base deflection is p = q_b − q_b,nominal. Every method takes plain numpy arrays and calls the
same compiled functions the environment steps with (:mod:`flexbase_env.dynamics`,
:mod:`flexbase_env.kinematics`).

Modelling choices (the thesis leaves them open; README "Modelling choices"): each link's centre of mass is at
``com_fraction`` (default ½) of its length and its inertia is about that centre (the base values
of Table II equal m L²/12); the payload is a mass at the end-effector with an optional
rotational inertia about it (0: a point mass); the base joints are
torsional springs about their nominal angles; D gives ζ = 2 % on each base mode, formed at the
reference configuration (nominal base, initial robot pose, with payload):
D = M_pp Φ diag(2 ζ ω_i) Φᵀ M_pp with K Φ = M_pp Φ Ω², Φᵀ M_pp Φ = I.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import scipy.linalg

from . import dynamics as dyn
from . import kinematics as kin
from .config import ConfigError, ModelConfig, load_model_config
from .params import N_PARAMS, P_D, P_G, P_GM, P_K, P_LEN, P_MU, P_PINV_RTOL, P_QNOM, P_SF, P_W2, N

_PINV_RTOL_DEFAULT = 1e-8


def _arr(x, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {a.shape}")
    return np.ascontiguousarray(a)


class FlexBaseModel:
    """Five-link planar chain: 2 braked flexible base joints + a 3-link redundant robot.

    Args:
        config: a :class:`ModelConfig`, a YAML path or mapping (default: Table II).
        payload_mass: payload mass, centre of mass at the end-effector (kg).
        robot_initial_deg: robot start configuration (deg); default ``config.robot_initial_deg``.
        payload_inertia: payload rotational inertia about the end-effector (kg·m²; 0 = point mass).
    """

    def __init__(
        self,
        config: ModelConfig | str | Path | Mapping | None = None,
        payload_mass: float = 0.0,
        robot_initial_deg=None,
        payload_inertia: float = 0.0,
    ) -> None:
        self.config = load_model_config(config)
        if not np.isfinite(payload_mass) or payload_mass < 0:
            raise ConfigError(
                f"payload_mass: must be a finite number in [0, inf), got {payload_mass!r}"
            )
        if not np.isfinite(payload_inertia) or payload_inertia < 0:
            raise ConfigError(
                f"payload_inertia: must be a finite number in [0, inf), got {payload_inertia!r}"
            )
        self.payload_mass = float(payload_mass)
        self.payload_inertia = float(payload_inertia)
        init = self.config.robot_initial_deg if robot_initial_deg is None else robot_initial_deg
        self.theta_initial = np.deg2rad(_arr(init, 3, "robot_initial_deg"))
        self.base_nominal = np.deg2rad(np.asarray(self.config.base_nominal_deg, dtype=float))
        self.lengths = np.array([lk.length for lk in self.config.links])
        self.stiffness = np.array(self.config.stiffness, dtype=float)
        self.prm = np.zeros(N_PARAMS)
        self._fill_inertia()
        self.prm[P_G : P_G + 2] = self.config.gravity
        self.prm[P_LEN : P_LEN + N] = self.lengths
        self.prm[P_K : P_K + 2] = self.stiffness
        self.prm[P_QNOM : P_QNOM + 2] = self.base_nominal
        self.prm[P_PINV_RTOL] = _PINV_RTOL_DEFAULT
        q0 = self.reference_configuration
        self.omega, self.modes = self.base_modes(q0)
        self.D = self._modal_damping(q0)
        self.prm[P_D : P_D + 4] = self.D.ravel()
        Mtt0 = self.mass_matrix(q0)[2:, 2:]
        self.prm[P_W2 : P_W2 + 9] = Mtt0.ravel()
        self.prm[P_SF] = np.trace(Mtt0) / 3.0

    # ------------------------------------------------------------------ construction helpers
    def _inertia_coefficients(self, n_links: int = N, payload: bool = True):
        """μ (5x5) and the first mass moments (5) of links 1..n_links (and the payload)."""
        links = self.config.links
        mu = np.zeros((N, N))
        gm = np.zeros(N)
        bodies = []
        for i, lk in enumerate(links[:n_links]):
            r = np.array([self.lengths[a] if a < i else 0.0 for a in range(N)])
            r[i] = lk.com_fraction * lk.length
            bodies.append((lk.mass, r))
        if payload:
            bodies.append((self.payload_mass, self.lengths.copy()))  # payload at the tip
        for m, r in bodies:
            mu += m * np.outer(r, r)
            gm += m * r
        mu += np.diag([lk.inertia if i < n_links else 0.0 for i, lk in enumerate(links)])
        if payload:
            mu[N - 1, N - 1] += self.payload_inertia  # the payload turns with the last link
        return mu, gm

    def _fill_inertia(self) -> None:
        mu, gm = self._inertia_coefficients()
        self.mu = mu
        self.prm[P_MU : P_MU + N * N] = mu.ravel()
        self.prm[P_GM : P_GM + N] = gm

    def base_modes(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Natural frequencies ω (rad/s) and mass-normalised mode shapes Φ of the base with the
        robot locked at q: K Φ = M_pp(q) Φ Ω² (linearised eq. 51, gravity off)."""
        Mpp = self.mass_matrix(q)[:2, :2]
        w2, phi = scipy.linalg.eigh(np.diag(self.stiffness), Mpp)
        return np.sqrt(np.maximum(w2, 0.0)), phi

    def structure_mass_matrix(self) -> np.ndarray:
        """Mass matrix (2x2) of the flexible base alone (base links, no robot, no payload) at
        the nominal base angles: the structure whose modes App. B uses (eq. B1)."""
        prm = self.prm.copy()
        prm[P_MU : P_MU + N * N] = self._inertia_coefficients(n_links=2, payload=False)[0].ravel()
        M = np.empty((N, N))
        dyn.mass_matrix_into(prm, self.reference_configuration, M)
        return M[:2, :2].copy()

    def modal_mass_matrix(self, kind: str = "structure") -> np.ndarray:
        """The mass matrix M (2x2) that defines the mass-normalised base modes (ΦᵀMΦ = I) of the
        modal B⁺ metric: ``"structure"`` the base without the robot (App. B), ``"coupled"``
        M_pp at the reference configuration with robot and payload (the modes of the damping)."""
        if kind == "structure":
            return self.structure_mass_matrix()
        if kind == "coupled":
            return self.mass_matrix(self.reference_configuration)[:2, :2].copy()
        raise ConfigError(f"modal_mass: must be one of ['structure', 'coupled'], got {kind!r}")

    def _modal_damping(self, q) -> np.ndarray:
        Mpp = self.mass_matrix(q)[:2, :2]
        omega, phi = self.base_modes(q)
        zeta = self.config.damping_ratio
        return Mpp @ phi @ np.diag(2.0 * zeta * omega) @ phi.T @ Mpp

    # ------------------------------------------------------------------ configurations
    @property
    def reference_configuration(self) -> np.ndarray:
        """q at rest before a maneuver: nominal base angles and the initial robot pose."""
        return np.concatenate([self.base_nominal, self.theta_initial])

    def base_deflection(self, q) -> np.ndarray:
        """p = q_b − q_b,nominal (2)."""
        q = _arr(q, N, "q")
        return q[:2] - self.base_nominal

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space mass matrix M(q) (5x5, symmetric positive definite)."""
        M = np.empty((N, N))
        dyn.mass_matrix_into(self.prm, _arr(q, N, "q"), M)
        return M

    def _terms(self, q, qd):
        M = np.empty((N, N))
        h = np.empty(N)
        g = np.empty(N)
        dyn.chain_terms(self.prm, _arr(q, N, "q"), _arr(qd, N, "qd"), M, h, g)
        return M, h, g

    def bias_forces(self, q, qd) -> np.ndarray:
        """Coriolis/centrifugal generalised forces h(q, q̇) (5); M q̈ + h + g(q) = Q."""
        return self._terms(q, qd)[1]

    def gravity_forces(self, q) -> np.ndarray:
        """Gravity generalised forces g(q) = ∂V/∂q (5); zero with the default (orbital) gravity."""
        return self._terms(q, np.zeros(N))[2]

    def mass_matrix_derivative(self, q, k: int) -> np.ndarray:
        """∂M/∂q_k (5x5), analytic."""
        if not 0 <= int(k) < N:
            raise ValueError(f"k: must be an integer in [0, {N - 1}], got {k!r}")
        dM = np.empty((N, N))
        dyn.mass_matrix_derivative(self.prm, _arr(q, N, "q"), int(k), dM)
        return dM

    def inertia_sensitivity(self, q, pd) -> np.ndarray:
        """G (2x3, eq. 75): column j = (∂M_pp/∂θ_j) ṗ."""
        G = np.empty((2, 3))
        dyn.inertia_sensitivity(self.prm, _arr(q, N, "q"), _arr(pd, 2, "pd"), G)
        return G

    @property
    def stiffness_matrix(self) -> np.ndarray:
        """K = diag(k1, k2) (N·m/rad)."""
        return np.diag(self.stiffness)

    @property
    def damping_matrix(self) -> np.ndarray:
        """D (2x2), 2 % modal damping formed at the reference configuration."""
        return self.D.copy()

    def base_acceleration(self, q, qd, thetadd) -> np.ndarray:
        """p̈ from eq. (51) with the robot joint accelerations θ̈ prescribed (§4.1)."""
        M, h, g = self._terms(q, qd)
        pdd = np.empty(2)
        dyn.base_acceleration(
            self.prm, _arr(q, N, "q"), _arr(qd, N, "qd"), _arr(thetadd, 3, "thetadd"), M, h, g, pdd
        )
        return pdd

    def robot_torques(self, q, qd, thetadd) -> np.ndarray:
        """Robot joint torques τ (eq. 52) that realise θ̈ while the base responds per eq. (51)."""
        M, h, g = self._terms(q, qd)
        thdd = _arr(thetadd, 3, "thetadd")
        pdd = np.empty(2)
        dyn.base_acceleration(self.prm, _arr(q, N, "q"), _arr(qd, N, "qd"), thdd, M, h, g, pdd)
        tau = np.empty(3)
        dyn.robot_torque(M, h, g, pdd, thdd, tau)
        return tau

    # ------------------------------------------------------------------ energies
    def kinetic_energy(self, q, qd) -> float:
        """½ q̇ᵀ M(q) q̇."""
        qd = _arr(qd, N, "qd")
        return 0.5 * float(qd @ self.mass_matrix(q) @ qd)

    def potential_energy(self, q) -> float:
        """½ pᵀ K p + gravity potential."""
        M = self.mass_matrix(q)
        return dyn.total_energy(self.prm, _arr(q, N, "q"), np.zeros(N), M)

    def total_energy(self, q, qd) -> float:
        """E_tot (eq. 68): kinetic + spring + gravity potential."""
        M = self.mass_matrix(q)
        return dyn.total_energy(self.prm, _arr(q, N, "q"), _arr(qd, N, "qd"), M)

    def base_energy(self, q, qd) -> float:
        """E_f = ½ ṗᵀ M_pp(q) ṗ + ½ pᵀ K p, the energy in the flexible base (eq. 70)."""
        M = self.mass_matrix(q)
        return dyn.base_energy(self.prm, _arr(q, N, "q"), _arr(qd, N, "qd"), M)

    # ------------------------------------------------------------------ kinematics
    def robot_jacobian(self, theta) -> np.ndarray:
        """J (2x3) of the end-effector position in {X0} with respect to θ."""
        J = np.empty((2, 3))
        kin.jacobian_terms(self.prm, _arr(theta, 3, "theta"), np.zeros(3), J, np.empty(2))
        return J

    def robot_jacobian_rate(self, theta, thetad) -> np.ndarray:
        """J̇ (2x3)."""
        Jd = np.empty((2, 3))
        kin.jacobian_rate(self.prm, _arr(theta, 3, "theta"), _arr(thetad, 3, "thetad"), Jd)
        return Jd

    def null_space(self, theta) -> np.ndarray:
        """Unit vector S with J S = 0 (3); its sign is arbitrary but continuous in θ."""
        S = np.empty(3)
        kin.null_space(self.robot_jacobian(theta), S)
        return S

    def jacobian_pinv(self, theta, rtol: float = _PINV_RTOL_DEFAULT) -> np.ndarray:
        """J⁺ (3x2) by SVD; singular values below rtol·σ_max are dropped."""
        Jp = np.empty((3, 2))
        kin.pinv_2x3(self.robot_jacobian(theta), rtol, Jp)
        return Jp

    def jacobian_singular_values(self, theta) -> np.ndarray:
        """Singular values of J, largest first (2)."""
        s = kin.pinv_2x3(self.robot_jacobian(theta), 0.0, np.empty((3, 2)))
        return np.array(s)

    def control_influence(self, q) -> np.ndarray:
        """B = M_pθ S (2), the control influence of the redundancy on the base (§4.4)."""
        q = _arr(q, N, "q")
        return self.mass_matrix(q)[:2, 2:] @ self.null_space(q[2:])

    def ee_position_relative(self, theta) -> np.ndarray:
        """End-effector position in {X0} (2)."""
        return kin.ee_relative(self.prm, _arr(theta, 3, "theta"))

    def joint_positions(self, q) -> np.ndarray:
        """Inertial positions of joints 1..5 and of the end-effector (6x2)."""
        return dyn.joint_positions(self.prm, _arr(q, N, "q"))

    def ee_position_inertial(self, q) -> np.ndarray:
        """End-effector position in the inertial frame (2)."""
        return self.joint_positions(q)[-1].copy()

    def robot_base_frame(self, q) -> tuple[np.ndarray, float]:
        """Inertial origin and orientation (rad) of {X0}, the robot-base frame."""
        q = _arr(q, N, "q")
        return self.joint_positions(q)[2].copy(), float(q[0] + q[1])
