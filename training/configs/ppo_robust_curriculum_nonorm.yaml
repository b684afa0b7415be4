# The curriculum config without VecNormalize (issue 12: "observations scaled to order one ...
# so PPO learns without VecNormalize"): ppo_robust_curriculum.yaml with `normalize: false`
# (neither the observations nor the rewards normalized) and the env's default reward weights
# (time 1, progress 1, deviation 1, action 0.1, success 5, failure 5; with the config's
# failure 100, success 50, deviation 2 scaled by 0.1 and no VecNormalize, 2 seeds never loaded
# in 1M steps).
# `rodsleeve sweep --config training/configs/ppo_robust_curriculum_nonorm.yaml --seeds 0-4
# --eval-delays 0,1`; results in docs/training.md ("Paying for time, and training without
# VecNormalize").
default: &default
  n_timesteps: !!float 1.5e6
  n_envs: 32
  policy: MlpPolicy
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)"
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.998
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.005

RodSleeve/Restabilize-v0:
  <<: *default
  env_kwargs:
    alpha_range: [0.33161255787892263, 0.3665191429188092]
    time_tol: 0.0
  env_wrapper:
    - training.wrappers.ResetOptions: {options: {damping: [0.04, 0.06]}}
    - training.wrappers.ActionDelay: {delay: [0, 1]}
    - training.wrappers.ObservationNoise: {std: 0.01}

rodsleeve:
  default:
    batched: true
    eval_freq: 250000
    eval_episodes: 32
    eval_seed: 20000
    checkpoint_freq: 1000000
  RodSleeve/Restabilize-v0:
    curriculum:
      - {until: 0.2, env_kwargs: {settle_tol: 0.2, straight_tol: 0.05}}
      - {until: 0.4, env_kwargs: {settle_tol: 0.05}}
      - {until: 0.6, env_kwargs: {settle_tol: 0.025}}
