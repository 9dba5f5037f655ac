# PPO on FlexBase-v0 (law RW-DE, weighting W1): the recipe of the v0 policy
# supervisors/policies/ppo_rw_de_W1 (supervisor `ppo_v0`). The env defaults are now FlexBase-v1,
# so the v0 settings are given explicitly below; the v1 recipe is configs/train/ppo_v1.yaml.
# Validated by flexbase.train.config (unknown keys / wrong types are errors). Run:
#   flexbase-train --config configs/train/ppo.yaml --out runs/ppo_rw_de_W1
env:
  law: rw_de
  weighting: W1
  maneuver_mix: {T: 0.25, Y: 0.25, random: 0.5}   # per-episode maneuver probabilities
  gamma_min: 1.0e-5          # action a in [-1, 1] -> gamma = gamma_min ** ((1 - a) / 2)
  overrides:                 # any EnvConfig key (configs/env/default.yaml)
    # FlexBase-v0's settings (flexbase_env.V0_ENV_SETTINGS), the defaults when the policy was trained
    wrench_metric: joint
    control_dt: null
    substeps: 4
    reward: {speed_weight: 100.0, baseline_subtract: true}
    # speed_weight 100 (default 10) keeps the peak joint speed under 135 deg/s; baseline_subtract:
    # energy term -(E_f - E_f,baseline(t))/mean E_f,baseline, same optimum, return independent of
    # the maneuver's difficulty (far lower variance across maneuvers)
  random_maneuver: null      # generator ranges (null: configs/maneuvers/random.yaml)
n_envs: 4
vec_env: dummy               # dummy | subproc
n_timesteps: 1000000
policy: MlpPolicy
policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.5, ortho_init: true}
# std of a: exp(-2.5) = 0.08. A wider noise biases training: gamma is averaged over steps, and the
# mean of gamma_min**((1-a)/2) grows like exp((ln(gamma_min) sigma)^2 / 8) (x10 at sigma = 0.37),
# so a policy trained with wide noise goes unstable when run deterministically.
init_action: 0.8             # initial mean action: gamma = 1e-5**0.1 = 0.32 (a = 0 is 3e-3: unstable on T)
learning_rate: lin_1.0e-4     # linear decay to 0 (lin_3e-4 / lin_1.5e-4: validation return collapses after ~150-200k steps)
n_steps: 2048                # per env; 4 x 2048 = 8192 steps (~12 episodes) per update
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
eval: {freq: 25000, n_random: 8, seed: 1000, deterministic: true}   # eval.seed outside [seed, seed + n_envs)
checkpoint_freq: 50000
tensorboard: false           # true writes TensorBoard logs (the shipped policy was trained with false)
torch_threads: 1
device: cpu
