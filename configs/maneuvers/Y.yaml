# Trajectory Y (§6): 1000 lb payload moved by d_m in {X0} in T_m seconds (eq. 126).
name: Y
payload_mass: 453.59      # kg (1000 lb)
d_m: [-1.12, 0.06]        # m, in the robot-base frame {X0}
T_m: 3.5                  # s
