description: learned residual-fuzzy supervisor (round 3; stateful and base-scale features, a learned choice among the fuzzy cases and fixed 1e-3, 1e-2 read from the summary features), trained by CMA-ES on FlexBase-v1 (rw_de / W1; "policies/..." is relative to the supervisors package)
type: residual
path: policies/residual_v3_rw_de_W1
