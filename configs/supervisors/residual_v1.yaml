description: the first residual-fuzzy policy (format /1; linear on the current observation, fuzzy case 1), trained by CMA-ES on FlexBase-v1 (rw_de / W1)
type: residual
path: policies/residual_v1_rw_de_W1
