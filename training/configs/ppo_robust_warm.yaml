# Robust Restabilize with a warm start (issue 13): ppo_robust_lowstd.yaml (the robust scenes:
# tilt 19-21 deg, damping 0.04-0.06, action delay 0-1 step drawn per episode, 0.01 lbar of
# position noise; exploration std 0.135, gamma 0.998) whose policy starts from behaviour
# cloning of the CEM's open-loop schedule on the nominal scene (training/warmstart.py; the
# CEM is seeded with the run's seed). From a random policy most seeds never find the careful
# arrival at p_goal (docs/training.md, "Why robust seeds fail"); the schedule has it, PPO adds
# the feedback that the randomized scenes need. Results: docs/training.md ("Warm-started
# robust Restabilize, 5 seeds").
default: &default
  n_timesteps: !!float 1e6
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
    reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}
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
    warm_start: {schedule: optimize, knots: 12, population: 64, iterations: 40}
