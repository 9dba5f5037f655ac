"""Layout of the flat parameter vector passed to the compiled kernels.

The hot path (law + integrator) is a set of numba functions that take *one* float64 array of
parameters, so that a step costs one dispatch. The offsets below name its entries; the vector
is built once per episode by :func:`flexbase_env.simulator.episode_params` from validated configs.
"""

from __future__ import annotations

N = 5  # joints: [base1, base2, robot1, robot2, robot3]
NB = 2  # base (flexible) joints
NR = 3  # robot joints

# inertia coefficients of the chain in absolute angles, mu[a, b] (5x5, row-major)
P_MU = 0
# first mass moments sum_i m_i r_ia, for gravity (5)
P_GM = 25
# gravity vector in the inertial frame (2)
P_G = 30
# link lengths (5)
P_LEN = 32
# base joint stiffness k1, k2 (2)
P_K = 37
# base damping matrix D (2x2, row-major)
P_D = 39
# nominal base angles q_b,nominal (2)
P_QNOM = 43
# W2 = M_thetatheta(q0) (3x3, row-major)
P_W2 = 45
# W3 scale factor sf = trace(M_thetatheta(q0)) / 3
P_SF = 54
# joint speed limit used by W3 (rad/s)
P_THDMAX = 55
# control period Δt of the redundancy law (eqs. 103, 111, 117: the gain is γ/Δt; the law's θ̈ is
# held over it) and RK4 sub-steps per control period
P_DT = 56
P_NSUB = 57
# law id and weighting id (see laws.LAW_IDS, laws.WEIGHTING_IDS)
P_LAW = 58
P_WGT = 59
# pseudo-inverse tolerances: singular values below rtol * sigma_max are dropped (J);
# B is treated as zero when ||B|| <= b_rtol * ||M_ptheta||_F
P_PINV_RTOL = 60
P_B_RTOL = 61
# maneuver: d_m (2), T_m, initial relative end-effector position (2)
P_DM = 62
P_TM = 64
P_XREL0 = 65
# nominal pose of {X0}: inertial origin (2) and orientation (1)
P_X0NOM = 67
P_PHI0NOM = 69
# largest |thetad_i| / thetad_max used inside W3 (keeps W3 finite and monotone)
P_W3_RMAX = 70
# control periods per env step: the env step (the supervisor's decision period, γ held) is
# P_NCTRL · Δt
P_NCTRL = 71
# metric of the least squares that B⁺ solves (eqs. 82, 118-120): 0 joint (B⁺ = Bᵀ/BᵀB),
# 1 modal (B⁺ = BᵀM⁻¹/(BᵀM⁻¹B), M the mass matrix that defines the base modes); P_WM holds
# M⁻¹ (2x2, row-major; the identity for the joint metric)
P_WMETRIC = 72
P_WM = 73
N_PARAMS = 77

# Diagnostics written by simulator.step (one row per step)
# The law's outputs (u, θ̈, τ, p̈) are those of the last control period of the env step (its
# start); with one control period per env step that is the start of the env step.
D_U = 0  # redundancy control u (scalar, 1 DoF redundancy)
D_THDD = 1  # commanded robot joint accelerations (3), held over the control period
D_TAU = 4  # robot joint torques at the start of the control period (3)
D_EF = 7  # base energy E_f at the end of the step
D_ERR = 8  # inertial RSS tracking error at the end of the step (eq. 123)
D_BNORM = 9  # ||B|| in the metric of B+ (joint: sqrt(BᵀB), modal: sqrt(BᵀM⁻¹B)), end of step
D_SIGMA = 10  # smallest singular value of J at the end of the step
D_XDD = 11  # commanded end-effector acceleration at the end of the step (2)
D_ERR_REL = 13  # end-effector error relative to {X0} at the end of the step
D_ETOT = 14  # total energy at the end of the step
D_GAMMA = 15  # gamma applied
D_PDD = 16  # base accelerations at the start of the control period (2)
D_TAUSQ = 18  # mean of τᵀτ over the control periods of the step (their starts)
D_THD_PEAK = 19  # largest |θ̇_i| at the ends of the control periods of the step
N_DIAG = 20
