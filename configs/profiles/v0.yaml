# Profile "v0" of `flexbase reproduce`: the settings of FlexBase-v0 (the package defaults up to
# 0.1.0, flexbase_env.config.V0_ENV_SETTINGS), given explicitly: B+ Euclidean in the joint
# torques, the law sampled at the env step (control_dt = dt = 0.01 s), RK4 with 4 sub-steps,
# point-mass payload.
description: FlexBase-v0 settings (B+ Euclidean in joint torques, control_dt = dt = 10 ms, 4 RK4 sub-steps, point-mass payload)
env:
  wrench_metric: joint
  modal_mass: structure
  control_dt: null
  substeps: 4
maneuvers: {}
model: {}
