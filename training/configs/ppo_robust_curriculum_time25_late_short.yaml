# A variant kept for the record (issue 13; shipped for a few hours on 2026-12-17, then replaced
# by ppo_robust_curriculum_time40_late_short.yaml, the same with the time weight 40): the success-tolerance curriculum
# of ppo_robust_curriculum.yaml with the time penalty's weight 25 in the true task only (as
# ppo_robust_curriculum_time25_late.yaml: an episode of the whole 75 T0 horizon pays -25; the
# loose stages keep the curriculum's weights, time 1) and the loose stages shortened to the
# first 30% of the steps (settle_tol 0.2 and straight_tol 0.05 up to 10%, settle_tol 0.05 up
# to 20%, 0.025 up to 30%; then the true task, 0.01 / 0.01, at the time weight 25).
# Scenes: tilt 19-21 deg, damping 0.04-0.06, delay 0-1 step, noise 0.01 lbar. Reward ranking
# holds: a success returns at least 50 + 1 - 25 - 2 - 0.1 = 23.9, any other episode at most 1.
# `rodsleeve sweep --config training/configs/ppo_robust_curriculum_time25_late_short.yaml
# --seeds 5-9 --eval-delays 0,1`; results in docs/training.md ("Shortening the loose stages"):
# 10 of 10 seeds (0-9) 100% at delay 0 and 1, time IQM 3.69 T0, nominal-scene IQM 3.62 T0.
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
      - {until: 0.1, env_kwargs: {settle_tol: 0.2, straight_tol: 0.05, reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}}}
      - {until: 0.2, env_kwargs: {settle_tol: 0.05, reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}}}
      - {until: 0.3, env_kwargs: {settle_tol: 0.025, reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}}}
