description: the previous PPO gamma policy for rw_de / W1, trained on FlexBase-v0 (joint B+, law sampled at 10 ms); warns when run on v1
type: ppo
path: policies/ppo_rw_de_W1
