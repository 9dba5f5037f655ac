"""Observation layout of ``FlexBase-v1`` (one flat float32 vector).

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

import numpy as np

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
    "speed_ratio_1",
    "speed_ratio_2",
    "speed_ratio_3",
    "thetad_1",
    "thetad_2",
    "thetad_3",
    "p_1",
    "p_2",
    "pd_1",
    "pd_2",
    "base_energy",
    "xdd_cmd_x",
    "xdd_cmd_y",
    "B_norm",
    "sigma_min_J",
    "theta_1",
    "theta_2",
    "theta_3",
    "gamma_prev",
)
assert len(OBS_NAMES) == OBS_DIM

#: every entry is clipped to ±OBS_CLIP (non-finite values become 0) by the compiled kernel
OBS_CLIP = 1e6


def bounds() -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the observation Box: ±OBS_CLIP, γ_prev in [0, 1] (float32)."""
    low = np.full(OBS_DIM, -OBS_CLIP, np.float32)
    high = np.full(OBS_DIM, OBS_CLIP, np.float32)
    low[GAMMA_PREV], high[GAMMA_PREV] = 0.0, 1.0
    return low, high
