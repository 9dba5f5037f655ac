# Profile "thesis_fit": the "thesis" profile at the initial pose chosen by the Table VI fit
# alone (benchmarks/table6_fit.py -> benchmarks/data/table6_fit.json: of 30 seeded feasible
# poses, pose 17 put the most fuzzy points on Y (4 of 32) inside Table VI's ranges). Fitted on
# Table VI; the §6-§7 findings are validated on it by `flexbase reproduce`.
description: thesis reading at the pose fitted to Table VI (θ0 = (16.3, -18.6, -77.8)°, nominal base (76.9, -108.1)°)
env:
  wrench_metric: modal
  modal_mass: structure
  control_dt: 0.001
  substeps: 1
maneuvers:
  T: {robot_initial_deg: [16.3, -18.6, -77.8]}
  Y: {robot_initial_deg: [16.3, -18.6, -77.8]}
model:
  base_nominal_deg: [76.9, -108.1]
