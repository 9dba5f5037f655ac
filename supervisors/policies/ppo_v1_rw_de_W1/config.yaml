algo: ppo
env:
  law: rw_de
  weighting: W1
  maneuver_mix:
    T: 0.25
    Y: 0.25
    random: 0.5
  gamma_min: 1.0e-05
  overrides:
    reward:
      speed_weight: 100.0
      baseline_subtract: true
  random_maneuver: null
  obs_features:
  - intensity
n_envs: 4
vec_env: dummy
n_timesteps: 1000000
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 64
  - 64
  activation_fn: tanh
  log_std_init: -2.5
  ortho_init: true
init_action: 0.4
learning_rate: lin_1.0e-4
n_steps: 2048
batch_size: 256
gamma: 0.995
gae_lambda: 0.98
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
clip_range: 0.2
n_epochs: 10
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
seed: 0
eval:
  freq: 25000
  n_random: 16
  seed: 1000
  deterministic: true
sac:
  buffer_size: 300000
  learning_starts: 10000
  train_freq: 1
  gradient_steps: 4
  tau: 0.005
  ent_coef: auto
  target_entropy: auto
checkpoint_freq: 100000
tensorboard: false
torch_threads: 1
device: cpu
meta:
  command: flexbase-train --config configs/train/ppo_v1_intensity.yaml --out /tmp/lv1/ppo_v1i_s0
    --seed 0 --no-progress
  seed: 0
  gamma_min: 1.0e-05
  resume: null
  out: /tmp/lv1/ppo_v1i_s0
  versions:
    python: 3.11.7
    stable_baselines3: 2.9.2
    torch: 2.13.0+cpu
    gymnasium: 1.4.0
    numpy: 2.4.6
  env_config:
    law: rw_de
    weighting: W1
    dt: 0.01
    control_dt: 0.001
    substeps: 1
    duration_factor: 2.0
    joint_speed_limit_deg_s: 135.0
    hard_speed_limit_deg_s: 360.0
    sigma_min_tol: 0.001
    pinv_rtol: 1.0e-08
    b_rtol: 1.0e-09
    w3_ratio_max: 0.999
    wrench_metric: modal
    modal_mass: structure
    reward:
      energy_weight: 1.0
      speed_weight: 100.0
      termination_weight: 5.0
      baseline_subtract: true
      speed_margin: 0.0
  started: '2026-12-15T00:50:26'
  result:
    status: completed
    num_timesteps: 1007616
    start_timesteps: 0
    wall_time_s: 573.3
    finished: '2026-12-15T01:00:01'
