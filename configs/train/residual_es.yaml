# CMA-ES training of the residual-fuzzy supervisor (flexbase.train.residual_es), round 3: a linear
# correction on 29 features (stateful + the base's log deflection and rate, which reveal the
# payload) on a learned softmax choice (in log gamma) among the four fuzzy cases and fixed gamma
# 1e-3, 1e-2, the choice reading only the 11 summary features; fitness = mean per-maneuver score
# of the energy ratio to the best qualified thesis competitor (fixed gammas, fuzzy cases).
# 102 parameters (docs/RESIDUAL.md, "Round 3").
algo: residual_es
env:
  law: rw_de
  weighting: W1
  overrides: {}              # any EnvConfig key; empty = the FlexBase-v1 defaults
  random_maneuver: null
residual_es:
  base_case: auto            # the fuzzy case with the best mean log energy ratio on the training set
  base: mixture              # case: that fuzzy case; mixture: a softmax choice among 4 cases + 2 fixed gammas
  gate_features: summary     # the mixture's gate reads the 11 summary features (all: the 29)
  feature_set: scale         # stateful + log10 |p|, log10 |pd| of the base and their running maxima
  hidden: 0                  # tanh units beside the linear correction (8 tried in round 2: no gain)
  scale: 1.0                 # the correction spans 10^-1 .. 10^1 of the base gamma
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
