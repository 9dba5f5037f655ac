# SAC on the FlexBase-v1 defaults beside the v1 PPO recipe (configs/train/ppo_v1.yaml: same env
# section, reward and validation set), adapted from configs/train/learned_sac.yaml: 4 batched
# envs (1 T, 1 Y, 2 random) instead of 16 and 2 gradient steps per batched step, i.e. one
# gradient step per 2 env steps instead of per 8 (docs/LEARNED.md, v1).
#   flexbase-train --config configs/train/sac_v1.yaml --out runs/sac_v1_s0 --seed 0
algo: sac
env:
  law: rw_de
  weighting: W1
  maneuver_mix: {T: 0.25, Y: 0.25, random: 0.5}   # batched: 1 T, 1 Y, 2 random of the 4 envs
  gamma_min: 1.0e-5
  overrides:
    reward: {speed_weight: 100.0, baseline_subtract: true}
  random_maneuver: null
n_envs: 4
vec_env: batched
n_timesteps: 150000
policy: MlpPolicy
policy_kwargs: {net_arch: [64, 64], activation_fn: relu, log_std_init: -2.5}
init_action: 0.4             # actor mean bias atanh(0.4): initial gamma = 0.032 (as ppo_v1.yaml)
learning_rate: 3.0e-4
batch_size: 256
gamma: 0.995
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}
sac: {buffer_size: 200000, learning_starts: 5000, train_freq: 1, gradient_steps: 2, tau: 0.005,
      ent_coef: auto_0.01, target_entropy: -3.0}
# target_entropy -3 keeps the exploration noise narrow: the mean of gamma_min ** ((1 - a)/2)
# grows with the noise of a (see configs/train/ppo.yaml)
seed: 0
eval: {freq: 25000, n_random: 16, seed: 1000, deterministic: true}   # the PPO v1 validation set
checkpoint_freq: 50000
tensorboard: false
torch_threads: 1
device: cpu
