# Default grid of `flexbase evaluate` (evaluate.config.EvaluateConfig; every key is validated).
# The baseline law (u = 0) of every maneuver is always run: every row is normalised by it.
supervisors:            # names of configs/supervisors/*.yaml (or fixed_<gamma>)
  - fixed_1e-5
  - fixed_1e-2
  - fixed_5e-2
  - fuzzy_case1
  - fuzzy_case2
  - fuzzy_case3
  - fuzzy_case4
  - ppo                 # skipped with a warning if supervisors/policies/ppo_rw_de_W1 is missing
maneuvers: [T, Y]       # T, Y, random:N (N seeded random maneuvers) or a maneuver mapping
laws: [rw_de]           # gpm | mm1 | rpa_de | rw_de
weightings: [W1]        # W1 | W2 | W3
env: {}                 # FlexBase-v0 overrides (any env config key but law/weighting), e.g. {dt: 0.01}
random_seed: 2026       # seed of random:N (reserved for evaluation: training uses other seeds)
jobs: null              # worker processes; null = os.cpu_count(), 1 = in-process
out: results/evaluate   # output directory (relative to the current directory)
plots: true             # write plots/*.png
progress: true          # progress bar
