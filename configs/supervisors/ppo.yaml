description: PPO gamma policy for rw_de / W1, trained on the FlexBase-v1 defaults ("policies/..." is relative to the supervisors package)
type: ppo
path: policies/ppo_v1_rw_de_W1
