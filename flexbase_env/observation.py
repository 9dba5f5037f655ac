"""Observation layout of ``FlexBase-v0`` (one flat float32 vector).

Every entry is a quantity the controller can measure *now*; nothing about the future of
the maneuver is included (the thesis' "operator" assumption, §4.2).

===== ===================  ===========================================  ==========
index name                 meaning                                      unit
===== ===================  ===========================================  ==========
0-2   ``speed_ratio``      robot joint speeds θ̇_i / θ̇_max (signed)       –
3-5   ``thetad``           robot joint speeds θ̇_i                        rad/s
6-7   ``p``                base deflection p = q_b − q_b,nominal          rad
8-9   ``pd``               base deflection rate ṗ (V_b in the thesis)     rad/s
10    ``base_energy``      E_f / mean E_f of the baseline run (eq. 70)    –
11-12 ``xdd_cmd``          current commanded end-effector acceleration   m/s²
                           in {X0} (eq. 126)
13    ``B_norm``           ‖B‖ = ‖M_pθ S‖, control influence (§4.4)       kg·m²
14    ``sigma_min_J``      smallest singular value of J                   m
15-17 ``theta``            robot joint angles θ_i (relative)              rad
18    ``gamma_prev``       γ applied at the previous step (0 at reset)    –
===== ===================  ===========================================  ==========
"""

from __future__ import annotations

SPEED_RATIO = slice(0, 3)
THETAD = slice(3, 6)
P = slice(6, 8)
PD = slice(8, 10)
BASE_ENERGY = 10
XDD_CMD = slice(11, 13)
B_NORM = 13
SIGMA_MIN_J = 14
THETA = slice(15, 18)
GAMMA_PREV = 18
OBS_DIM = 19

#: Names of the entries, index by index (used in docs, logs and tests).
OBS_NAMES: tuple[str, ...] = (
    "speed_ratio_1", "speed_ratio_2", "speed_ratio_3",
    "thetad_1", "thetad_2", "thetad_3",
    "p_1", "p_2",
    "pd_1", "pd_2",
    "base_energy",
    "xdd_cmd_x", "xdd_cmd_y",
    "B_norm",
    "sigma_min_J",
    "theta_1", "theta_2", "theta_3",
    "gamma_prev",
)
assert len(OBS_NAMES) == OBS_DIM
