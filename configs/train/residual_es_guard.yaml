# CMA-ES training of the residual-fuzzy supervisor (flexbase.train.residual_es) with the
# stateful features, a correction of up to 2 decades and a deploy-time speed guard: the search
# and the validation run without the guard; the saved policies (policy.json, best/policy.json)
# carry it (docs/RESIDUAL.md, "Scale 2 and the speed guard").
algo: residual_es
env:
  law: rw_de
  weighting: W1
  overrides: {}              # any EnvConfig key; empty = the FlexBase-v1 defaults
  random_maneuver: null
residual_es:
  base_case: auto            # the fuzzy case with the best mean log energy ratio on the training set
  feature_set: stateful      # the current features + running maxima and the step index
  hidden: 0
  scale: 2.0                 # the correction spans 10^-2 .. 10^2 of the fuzzy gamma
  gamma_min: 1.0e-5
  speed_guard: [0.5, 0.85]   # gamma >= gamma_min^(1 - rho), rho: max speed ratio from 0.5 to 0.85
  guard_in_training: false   # the guard is written into the saved policies only
  n_random: 96               # training: T, Y + 96 random maneuvers of train_seed
  train_seed: 3000
  popsize: 24
  generations: 90
  sigma0: 0.3
  hinge: 2.0
  margin: 0.02
  speed_margin: 0.97         # a peak >= 0.97 * 135 deg/s counts as a violation
  eval_every: 5
seed: 0
eval: {n_random: 16, seed: 1000}   # validation (model selection): T, Y + 16 random of seed 1000
