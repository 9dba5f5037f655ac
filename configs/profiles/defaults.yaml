# Profile "defaults" of `flexbase reproduce`: the package's shipped defaults, unchanged
# (joint-metric B+, law sampled at the env step dt = 0.01 s, point-mass payload).
description: package defaults (B+ Euclidean in joint torques, control_dt = dt = 10 ms, point-mass payload)
env: {}
maneuvers: {}
model: {}
