# The first residual-fuzzy recipe (the policy residual_v1): a linear correction (21 features of
# the current observation) on fuzzy case 1; otherwise as configs/train/residual_es.yaml.
algo: residual_es
env:
  law: rw_de
  weighting: W1
  overrides: {}              # any EnvConfig key; empty = the FlexBase-v1 defaults
  random_maneuver: null
residual_es:
  base_case: auto            # the fuzzy case with the best mean log energy ratio on the training set
  base: case
  feature_set: current
  hidden: 0
  scale: 1.0                 # the correction spans 10^-1 .. 10^1 of the fuzzy gamma
  gamma_min: 1.0e-5
  n_random: 96               # training: T, Y + 96 random maneuvers of train_seed
  train_seed: 3000
  popsize: 24
  generations: 60
  sigma0: 0.3
  hinge: 2.0
  margin: 0.02
  speed_margin: 0.97         # a peak >= 0.97 * 135 deg/s counts as a violation
  eval_every: 5
seed: 0
eval: {n_random: 16, seed: 1000}   # validation (model selection): T, Y + 16 random of seed 1000
