description: residual-fuzzy supervisor with a deploy-time speed guard (stateful features, a 2-decade correction on fuzzy case 1), trained by CMA-ES on FlexBase-v1 (rw_de / W1)
type: residual
path: policies/residual_guard_rw_de_W1
