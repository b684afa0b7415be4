# The curriculum config with time priced and the loose stages shortened (issue 13): as
# ppo_robust_curriculum_time25.yaml (the time penalty's weight 25: an episode of the whole
# 75 T0 horizon pays -25), with the loose success tests for the first 30% of the steps instead
# of 60% (settle_tol 0.2 and straight_tol 0.05 up to 10%, settle_tol 0.05 up to 20%, 0.025 up
# to 30%), so that the agents spend 70% of the budget on the true task while time is priced.
# Reward ranking still holds: a success returns at least 50 + 1 - 25 - 2 - 0.1 = 23.9, any
# other episode at most 1. Scenes as the curriculum config: tilt 19-21 deg, damping
# 0.04-0.06, delay 0-1 step, noise 0.01 lbar.
# `rodsleeve sweep --config training/configs/ppo_robust_curriculum_time25_short.yaml --seeds 0-4
# --eval-delays 0,1` (and --seeds 5-9); results in docs/training.md ("Shortening the loose
# stages"): seeds 0-4 reach a nominal-scene IQM of 3.50 T0 (1.23x the CEM optimum), but of ten
# seeds three fail or are slow (one stops loading altogether); NOT the shipped config.
default: &default
  n_timesteps: !!float 1.5e6
  n_envs: 32
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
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
    reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0, time: 25.0}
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
      - {until: 0.1, env_kwargs: {settle_tol: 0.2, straight_tol: 0.05}}
      - {until: 0.2, env_kwargs: {settle_tol: 0.05}}
      - {until: 0.3, env_kwargs: {settle_tol: 0.025}}
