# Defaults of FlexBase-v0 (flexbase_env.config.EnvConfig). Every key is validated.
law: rw_de                    # baseline | gpm | mm1 | rpa_de | rw_de   (Table III)
weighting: W1                 # W1 = M_tt(theta) | W2 = M_tt(theta0) | W3 (eq. 121)
dt: 0.01                      # s, sampling period; the commanded theta_dd is held over it
substeps: 4                   # RK4 sub-steps per sampling period
duration_factor: 2.0          # episode length = duration_factor * T_m (maneuver + settling)
joint_speed_limit_deg_s: 135.0   # theta_dot_max (W3, observation scaling, reward penalty)
hard_speed_limit_deg_s: 360.0    # "unstable": a joint speed beyond this ends the episode
sigma_min_tol: 1.0e-3         # m; smallest singular value of J below this ends the episode
pinv_rtol: 1.0e-8             # J+ by SVD: singular values below pinv_rtol * sigma_max dropped
b_rtol: 1.0e-9                # B+ = 0 when ||B|| <= b_rtol * ||M_ptheta||_F
w3_ratio_max: 0.999           # |theta_dot_i| / theta_dot_max is capped here inside W3
reward:
  energy_weight: 1.0          # w_E
  speed_weight: 10.0          # w_theta
  termination_weight: 5.0     # w_term, per remaining step
  baseline_subtract: false    # energy term E_f - E_f,baseline(t) instead of E_f (same optimum)
