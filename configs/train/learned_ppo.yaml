# The learned-supervisor PPO recipe tried (docs/LEARNED.md; RW-DE, W1) on the native batched env. NOT shipped: it loses to
# the then shipped ppo policy (now ppo_v0) on the test set (README "Oracle and learned supervisors",
# docs/LEARNED.md). Measured on the FlexBase-v0 settings; the env section does not pin them, so it
# now trains on v1.
#   flexbase-train --config configs/train/learned_ppo.yaml --out runs/learned_ppo --seed 200
algo: ppo
env:
  law: rw_de
  weighting: W1
  # batched: a fixed share of the 16 envs per maneuver (2 T, 2 Y, 12 random): the test set is
  # mostly random maneuvers, many of them low-energy, where the old policy kept gamma too high
  maneuver_mix: {T: 0.125, Y: 0.125, random: 0.75}
  gamma_min: 1.0e-5          # action a in [-1, 1] -> gamma = gamma_min ** ((1 - a) / 2)
  overrides:
    # energy term -(E_f - E_f,baseline(t)) / mean E_f,baseline: per-maneuver normalised, so a
    # low-energy maneuver weighs as much as T; the speed limit as a soft constraint with a 10 %
    # margin (penalty from 121.5 deg/s on, weight 100)
    reward: {speed_weight: 100.0, baseline_subtract: true, speed_margin: 0.1}
  random_maneuver: null
n_envs: 16
vec_env: batched             # one kernel call per step (flexbase_env.sb3.FlexBaseSB3VecEnv)
n_timesteps: 600000
policy: MlpPolicy
policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.5, ortho_init: true}
init_action: 0.8             # initial gamma = 1e-5**0.1 = 0.32
learning_rate: lin_1.0e-4
n_steps: 512                 # per env; 16 x 512 = 8192 steps per update
batch_size: 256
gamma: 0.995
gae_lambda: 0.98
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
clip_range: 0.2
n_epochs: 10
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}
seed: 0
eval: {freq: 50000, n_random: 16, seed: 1000, deterministic: true}   # validation: T, Y + 16 of seed 1000
checkpoint_freq: 100000
tensorboard: false
torch_threads: 1
device: cpu
