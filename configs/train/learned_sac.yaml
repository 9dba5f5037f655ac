# SAC beside the learned-supervisor PPO recipe (docs/LEARNED.md), same env, reward and batched envs (did not learn in 150k
# steps: README "Oracle and learned supervisors"). Measured on the FlexBase-v0 settings; it now trains on v1
# (the v1 adaptation: configs/train/sac_v1.yaml).
#   flexbase-train --config configs/train/learned_sac.yaml --out runs/learned_sac --seed 0
algo: sac
env:
  law: rw_de
  weighting: W1
  maneuver_mix: {T: 0.125, Y: 0.125, random: 0.75}   # 2 T, 2 Y, 12 random of the 16 envs
  gamma_min: 1.0e-5
  overrides:
    reward: {speed_weight: 100.0, baseline_subtract: true, speed_margin: 0.1}
  random_maneuver: null
n_envs: 16
vec_env: batched
n_timesteps: 300000
policy: MlpPolicy
policy_kwargs: {net_arch: [64, 64], activation_fn: relu, log_std_init: -2.5}
init_action: 0.8             # actor mean bias atanh(0.8): initial gamma = 0.32
learning_rate: 3.0e-4
batch_size: 256
gamma: 0.995
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}
sac: {buffer_size: 300000, learning_starts: 5000, train_freq: 1, gradient_steps: 2, tau: 0.005,
      ent_coef: auto_0.01, target_entropy: -3.0}
# train_freq 1 = one batched step (16 env steps) per update round, gradient_steps 2 per round;
# target_entropy -3 (below the default -1) keeps the exploration noise narrow: the mean of
# gamma_min ** ((1 - a)/2) grows with the noise of a (see configs/train/ppo.yaml)
seed: 0
eval: {freq: 50000, n_random: 16, seed: 1000, deterministic: true}
checkpoint_freq: 100000
tensorboard: false
torch_threads: 1
device: cpu
