# Profile "thesis" of `flexbase reproduce`: the readings judged closest to the thesis' TEXT,
# chosen before any claim was checked (reasoning in docs/REPRODUCTION.md, "Profiles"):
# - B+ solves the least squares of eqs. 82 and 118-120 in the coordinates the thesis writes the
#   base in: mass-normalised modal coordinates (eq. 51), the modes being those of the flexible
#   base WITHOUT the robot (App. B: Lambda holds "the natural frequencies of the flexible base
#   without the robot"; the modal mass of the structure is I and the robot adds Phi^T H_pp Phi).
# - Dt of eqs. 103, 111, 117 is the redundancy controller's sampling time, not the supervisor's
#   decision period; the text gives no value. 1 ms (a 1 kHz joint-level controller) keeps the
#   one-step-ahead Euler prediction of eq. 103 accurate against the base periods (0.5-2.3 s)
#   and the joint dynamics; the supervisor still picks gamma every 10 ms. RK4 with one
#   sub-step per 1 ms period (0.25 ms sub-steps are not needed at these frequencies).
# - The payload is the "concentrated mass" of §5: no rotational inertia.
description: thesis reading (modal B+ with the modes of the base without the robot, control_dt = 1 ms, point-mass payload)
env:
  wrench_metric: modal
  modal_mass: structure
  control_dt: 0.001
  substeps: 1
maneuvers: {}
model: {}
