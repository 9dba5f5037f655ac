description: learned correction on a fuzzy case, trained by CMA-ES on FlexBase-v1 (rw_de / W1; "policies/..." is relative to the supervisors package)
type: residual
path: policies/residual_v1_rw_de_W1
