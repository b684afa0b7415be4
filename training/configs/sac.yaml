# SAC hyperparameters in the rl-zoo3 layout, keyed by env id (see ppo.yaml for the rules).
# Off-policy: one gradient step per vector step (n_envs environment steps), so few rods at
# a time.
default: &default
  n_timesteps: !!float 5e5
  n_envs: 4
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.ReLU)"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto

RodSleeve/Restabilize-v0:
  <<: *default
  env_kwargs:
    # the scene distribution and reward weights of ppo.yaml (docs/training.md)
    alpha_range: [0.33161255787892263, 0.3665191429188092]
    reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}
  env_wrapper:
    - training.wrappers.ResetOptions: {options: {damping: [0.04, 0.06]}}

# project-only settings of `rodsleeve train` (keys in training/config.py:SPECIAL_KEYS)
rodsleeve:
  default:
    batched: true
    eval_freq: 50000
    eval_episodes: 32
    eval_seed: 20000
    checkpoint_freq: 100000
