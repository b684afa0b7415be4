# A variant of the curriculum config (issue 13), kept for the record: the time penalty's weight
# 25 (as ppo_robust_curriculum_time25.yaml) in the true task only; the three loose stages keep
# the shipped weights (time 1), so that the seeds learn to succeed before time is priced.
# Validation (and the best model) use the true task's weights. `rodsleeve sweep --config
# training/configs/ppo_robust_curriculum_time25_late.yaml --seeds 0-4 --eval-delays 0,1`;
# results in docs/training.md ("Paying for time"): 5 of 5 seeds 100%, nominal-scene IQM
# 3.98 T0 (1.40x the CEM optimum); NOT the shipped config.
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
      - {until: 0.2, env_kwargs: {settle_tol: 0.2, straight_tol: 0.05, reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}}}
      - {until: 0.4, env_kwargs: {settle_tol: 0.05, reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}}}
      - {until: 0.6, env_kwargs: {settle_tol: 0.025, reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}}}
