# PPO on the FlexBase-v1 defaults (law RW-DE, weighting W1): the v0 policy's recipe
# (configs/train/ppo.yaml: 4 envs x 2048 steps per update, the same reward, hyperparameters and
# 1M steps) on the v1 env (the env defaults: modal B+, control_dt 1 ms, 1 RK4 sub-step), with a
# lower initial gamma. The shipped `ppo` adds observation features: ppo_v1_intensity.yaml
# (docs/LEARNED.md, v1).
#   flexbase-train --config configs/train/ppo_v1.yaml --out runs/ppo_v1_s0 --seed 0
algo: ppo
env:
  law: rw_de
  weighting: W1
  maneuver_mix: {T: 0.25, Y: 0.25, random: 0.5}   # per-episode maneuver probabilities
  gamma_min: 1.0e-5          # action a in [-1, 1] -> gamma = gamma_min ** ((1 - a) / 2)
  overrides:                 # any EnvConfig key; none of the v1 settings is overridden
    reward: {speed_weight: 100.0, baseline_subtract: true}
  random_maneuver: null
n_envs: 4
vec_env: dummy
n_timesteps: 1000000
policy: MlpPolicy
policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.5, ortho_init: true}
init_action: 0.4             # initial gamma = 1e-5**0.3 = 0.032, between the strongest fixed
                             # gammas on v1 (1e-2, 5e-2); 0.8 (gamma 0.32, the v0 recipe) hardly
                             # moved in 1M steps on v1 (docs/LEARNED.md)
learning_rate: lin_1.0e-4
n_steps: 2048                # per env; 4 x 2048 = 8192 steps per update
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
eval: {freq: 25000, n_random: 16, seed: 1000, deterministic: true}   # validation: T, Y + 16 of seed 1000 (v1 env)
checkpoint_freq: 100000
tensorboard: false
torch_threads: 1
device: cpu
