# The robust Restabilize config of issue 13 (rl-zoo3 layout, as training/configs/ppo.yaml):
# the shipped entry plus one step of action latency drawn per episode (0 or 1 control
# step, 0.05 T0) and 0.01 lbar of noise on the measured positions, so that the agent holds
# under latency. `rodsleeve sweep --config training/configs/ppo_robust.yaml --seeds 0-4`
# trains it on 5 seeds; results in docs/training.md ("Robust Restabilize, 5 seeds").
default: &default
  n_timesteps: !!float 6e6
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
