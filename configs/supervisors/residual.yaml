description: learned residual-fuzzy supervisor (stateful features, a learned choice among the fuzzy cases and fixed 1e-3, 1e-2), trained by CMA-ES on FlexBase-v1 (rw_de / W1; "policies/..." is relative to the supervisors package)
type: residual
path: policies/residual_v2_rw_de_W1
