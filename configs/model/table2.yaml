# The thesis' test model (§5, Table II). Centre of mass at mid-length, inertia about the centre
# of mass (the base values equal m L^2 / 12). Angles in degrees, SI units otherwise.
links:
  - {length: 6.4, mass: 138.6, inertia: 471.8, com_fraction: 0.5}   # base 1: SRMS shoulder + upper boom
  - {length: 7.1, mass: 87.6, inertia: 363.4, com_fraction: 0.5}    # base 2: SRMS elbow + lower boom
  - {length: 1.0, mass: 56.8, inertia: 56.8, com_fraction: 0.5}     # robot link 1
  - {length: 0.5, mass: 34.1, inertia: 34.1, com_fraction: 0.5}     # robot link 2
  - {length: 0.5, mass: 22.7, inertia: 22.7, com_fraction: 0.5}     # robot link 3
stiffness: [1.02e+6, 2.6e+6]      # N m / rad, base joints 1 and 2
damping_ratio: 0.02             # 2 % modal damping on each base mode
gravity: [0.0, 0.0]             # in orbit
base_nominal_deg: [60.0, -100.0]
robot_initial_deg: [0.0, 75.0, 75.0]   # EE at (0.70, 0.73) m in {X0}; see README "Initial configuration"
