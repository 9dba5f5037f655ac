# Trajectory T (§6): 2500 lb payload moved by d_m in {X0} in T_m seconds (eq. 126).
name: T
payload_mass: 1133.98     # kg (2500 lb)
d_m: [-0.78, 0.15]        # m, in the robot-base frame {X0}
T_m: 3.0                  # s
