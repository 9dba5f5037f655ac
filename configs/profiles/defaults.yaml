# Profile "defaults" of `flexbase reproduce`: the package's defaults (FlexBase-v1), whatever they
# are. Since v1 they are the "thesis" reading (modal B+ with the modes of the base without the
# robot, control_dt = 1 ms, 1 RK4 sub-step); a test keeps the two equal, so the report runs
# "thesis" and "v0" (the old defaults) instead.
description: package defaults (FlexBase-v1 = the thesis reading)
env: {}
maneuvers: {}
model: {}
