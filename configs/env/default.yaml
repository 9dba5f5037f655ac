# Defaults of FlexBase-v0 (flexbase_env.config.EnvConfig). Every key is validated.
law: rw_de                    # baseline | gpm | mm1 | rpa_de | rw_de   (Table III)
weighting: W1                 # W1 = M_tt(theta) | W2 = M_tt(theta0) | W3 (eq. 121)
dt: 0.01                      # s, env step: the supervisor's decision period (gamma held over it)
control_dt: null              # s, sampling time Dt of the redundancy law (eqs. 103, 111, 117; gain
                              #   gamma/Dt; theta_dd held over it); dt = n*control_dt; null = dt
substeps: 4                   # RK4 sub-steps per sampling period
duration_factor: 2.0          # episode length = duration_factor * T_m (maneuver + settling)
joint_speed_limit_deg_s: 135.0   # theta_dot_max (W3, observation scaling, reward penalty)
hard_speed_limit_deg_s: 360.0    # "unstable": a joint speed beyond this ends the episode
sigma_min_tol: 1.0e-3         # m; smallest singular value of J below this ends the episode
pinv_rtol: 1.0e-8             # J+ by SVD: singular values below pinv_rtol * sigma_max dropped
b_rtol: 1.0e-9                # B+ = 0 when ||B|| <= b_rtol * ||M_ptheta||_F
w3_ratio_max: 0.999           # |theta_dot_i| / theta_dot_max is capped here inside W3
wrench_metric: joint          # metric of the least squares B+ solves (eqs. 82, 118-120):
                              #   joint B+ = B^T/(B^T B) | modal B+ = B^T M^-1/(B^T M^-1 B)
modal_mass: structure         # modal metric only: M that defines the base modes, structure = the
                              #   base links without the robot (App. B) | coupled = M_pp(q0) with
                              #   robot and payload (the modes of today's damping)
reward:
  energy_weight: 1.0          # w_E
  speed_weight: 10.0          # w_theta
  termination_weight: 5.0     # w_term, per remaining step
  baseline_subtract: false    # energy term E_f - E_f,baseline(t) instead of E_f (same optimum)
