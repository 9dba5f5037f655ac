# Profile "thesis_coupled": the thesis profile with the other reading of the modes (docs/REPRODUCTION.md,
# "Profiles"): M = M_pp at the reference configuration with robot and payload (the modes the
# damping is formed on), reported beside the "thesis" profile.
description: thesis reading with coupled-base modes (modal B+ with M_pp(q0) incl. robot and payload, control_dt = 1 ms)
env:
  wrench_metric: modal
  modal_mass: coupled
  control_dt: 0.001
  substeps: 1
maneuvers: {}
model: {}
