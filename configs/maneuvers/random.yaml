# Ranges of the seeded random-maneuver generator (uniform draws). Paths that leave the
# workspace band (0.35 m .. 1.85 m from the robot base) are redrawn.
payload_mass: [0.0, 1200.0]     # kg
distance: [0.2, 1.15]           # m, |d_m|
direction_deg: [135.0, 225.0]   # direction of d_m in {X0}
T_m: [2.5, 4.5]                 # s
