# A variant of the robust Restabilize config (issue 13), kept for the record: ppo_robust.yaml with a
# 7x smaller initial exploration noise (log_std_init -2: std 0.135 instead of 1 on an action
# in [-1, 1]) and a longer discount (gamma 0.998 instead of 0.995). Why (docs/training.md,
# "Why robust seeds fail"): with std 1 the load jitters by up to 0.05 per step at the load
# cap, more than the 0.01 settle tolerance, so stochastic rollouts rarely settle; and with
# gamma 0.995 a success after 60 T0 is worth 0.12 (50 x 0.995^1200), no more than arriving
# early, so the policies arrive vibrating and ring down for 50-75 T0. On 5 seeds at 1.5M
# steps: 58/75/98/15/77% success at 35-69 T0 (mean 0.65 [0.36, 0.85]): every seed succeeds
# sometimes, none reliably or fast; NOT the shipped config (docs/training.md, "Why robust
# seeds fail, and a low-noise variant"). Everything else, including the scenes, delay 0-1
# and 0.01 lbar of noise, is ppo_robust.yaml's.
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
