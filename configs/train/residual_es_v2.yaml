# CMA-ES training of the round-2 residual-fuzzy supervisor (`residual_v2`; flexbase.train.residual_es): a
# linear correction (25 stateful features) on a learned softmax choice (in log gamma) among the four
# fuzzy cases and fixed gamma 1e-3, 1e-2; fitness = mean per-maneuver score of the energy ratio
# to the best qualified thesis competitor (fixed gammas, fuzzy cases). 182 parameters.
algo: residual_es
env:
  law: rw_de
  weighting: W1
  overrides: {}              # any EnvConfig key; empty = the FlexBase-v1 defaults
  random_maneuver: null
residual_es:
  base_case: auto            # the fuzzy case with the best mean log energy ratio on the training set
  base: mixture              # case: that fuzzy case; mixture: a softmax choice among 4 cases + 2 fixed gammas
  feature_set: stateful      # current + running maxima of log Ef, log |xdd_cmd|, |speed_ratio|, step index
  hidden: 0                  # tanh units beside the linear correction (8 tried: no gain)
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
