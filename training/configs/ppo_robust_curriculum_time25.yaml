# A variant of the curriculum config (issue 13), kept for the record: ppo_robust_curriculum.yaml
# with the time penalty's weight 25 instead of 1 (reward_weights.time: an episode of the whole
# 75 T0 horizon pays -25, i.e. -1/3 per T0 on top of the discount), to push the agents toward
# the optimized schedule's speed on the nominal scene. Reward ranking still holds: a success
# returns at least 50 + 1 - 25 - 2 - 0.1 = 23.9, any other episode at most 1.
# `rodsleeve sweep --config training/configs/ppo_robust_curriculum_time25.yaml --seeds 0-4
# --eval-delays 0,1`; results in docs/training.md ("Paying for time"): 4 of 5 seeds at
# 3.6-3.9 T0 (100%), one at 66%; NOT the shipped config.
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
      - {until: 0.2, env_kwargs: {settle_tol: 0.2, straight_tol: 0.05}}
      - {until: 0.4, env_kwargs: {settle_tol: 0.05}}
      - {until: 0.6, env_kwargs: {settle_tol: 0.025}}
