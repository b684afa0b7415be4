# PPO hyperparameters in the rl-zoo3 layout, keyed by env id: `python -m rl_zoo3.train --algo
# ppo --env RodSleeve/Restabilize-v0 --gym-packages envs --conf-file training/configs/ppo.yaml`
# reads them as they are, and so does `rodsleeve train` (training/config.py). Entries share
# `default` through YAML merge keys (`<<: *default`: a shallow merge). Plain data: write
# scientific notation as `!!float 1e6`; the policy_kwargs string is parsed by the project,
# never evaluated. Angles in radians. Project-only settings (validation, checkpoints, the
# batched env) are in the `rodsleeve` entry at the end, which zoo ignores. Results and
# commands: docs/training.md.
default: &default
  n_timesteps: !!float 1e6
  n_envs: 32
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh)"
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  # a small entropy bonus keeps the policy's std from collapsing before it finds a fast
  # schedule (Restabilize without it: the std fell to 0.04 and the policy drifted to 60 T0)
  ent_coef: 0.005

RodSleeve/Restabilize-v0:
  <<: *default
  n_timesteps: !!float 6e6
  env_kwargs:
    # the scene distribution of the evaluation: tilt 19..20..21 deg around the default
    # scene (q = 0.3, lhat = 0.5, modal N = 4), damping 0.04..0.06 (default 0.05)
    alpha_range: [0.33161255787892263, 0.3665191429188092]
    # failures must cost more than the time a slow success takes (default weights: a quick
    # ejection would pay better than a success after 25 T0)
    reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}
    # train on the fixed-substep Ritz model (time_tol 0: about 6x faster than the
    # error-controlled default); the shipped policy is checked on model="reference"
    # (docs/training.md: 100% at 7.69 T0 here, 8.02 T0 there)
    time_tol: 0.0
  env_wrapper:
    - training.wrappers.ResetOptions: {options: {damping: [0.04, 0.06]}}

RodSleeve/Tilt-v0:
  <<: *default
  n_timesteps: !!float 3e6
  env_kwargs:
    # working tilt alpha_0 drawn in [alpha_max + 2, alpha_max + 4] deg = [28.79, 30.79] deg
    # (alpha_max(0.3) = 26.79 deg: no constant tilt restabilizes there); the tilt range
    # is the default (alpha - 10 deg, alpha) = [20.79, 30.79] deg
    alpha: 0.5373576931288214
    alpha_range: [0.5024511080889349, 0.5373576931288214]
    # the agent steers the tilt; the load ramps to p_goal over load_ramp_time (20 T0).
    # With the load as a second action PPO found no success in 1.5M steps (it loaded to
    # p = 0.41 at the working tilt and waited for the time limit)
    control_load: false
    # tilt 2 (default 10): the potential-based tilt term charges the excursion below
    # alpha_0 up front; at 10 it outweighed the progress of loading at the low tilt
    reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0, tilt: 2.0, time: 0.5}
  env_wrapper:
    - training.wrappers.ResetOptions: {options: {damping: [0.04, 0.06]}}

RodSleeve/Track-v0:
  <<: *default
  n_timesteps: !!float 5e6
  gamma: 0.99
  env_kwargs:
    # fast references, where the open-loop oracle schedule lags and rings (its error is
    # 0.32 at a 4 T0 period, 0.20 at 5 T0, 0.06 at 6 T0)
    reference_period: [4.0, 6.0]
    reward_weights: {failure: 100.0}
  env_wrapper:
    - training.wrappers.ResetOptions: {options: {damping: [0.04, 0.06]}}

# project-only settings of `rodsleeve train` (keys in training/config.py:SPECIAL_KEYS)
rodsleeve:
  default:
    batched: true
    eval_freq: 200000
    eval_episodes: 32
    eval_seed: 20000
    checkpoint_freq: 500000
  RodSleeve/Restabilize-v0: {eval_freq: 250000}
  RodSleeve/Tilt-v0: {eval_freq: 250000}
  RodSleeve/Track-v0: {eval_freq: 250000}
