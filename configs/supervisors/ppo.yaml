description: PPO gamma policy for rw_de / W1 ("policies/..." is relative to the supervisors package)
type: ppo
path: policies/ppo_rw_de_W1
