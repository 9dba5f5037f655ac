description: the round-2 residual-fuzzy policy (stateful features, a learned choice among the fuzzy cases and fixed 1e-3, 1e-2 on all 25 features), trained by CMA-ES on FlexBase-v1 (rw_de / W1)
type: residual
path: policies/residual_v2_rw_de_W1
