# The robust Tilt config of issue 13 (rl-zoo3 layout, as training/configs/ppo.yaml): the
# shipped Tilt entry (working tilt alpha_0 in [alpha_max + 2, alpha_max + 4] deg, where no
# constant tilt restabilizes; the agent steers the tilt, the load ramps over 20 T0; damping
# 0.04..0.06) plus one step of action latency drawn per episode (0 or 1 control step,
# 0.05 T0) and 0.01 lbar of noise on the measured positions (the shipped entry's agent
# succeeds in 0% at one step of delay). Trained on the fixed-substep modal model (time_tol
# 0, as ppo_robust.yaml); evaluated on the default model and on model="reference". Run it
# on 5 seeds with
#   rodsleeve sweep --env RodSleeve/Tilt-v0 --config training/configs/ppo_robust_tilt.yaml \
#       --seeds 0-4 --num-cpus 1 --cpus-per-trial 1 --out sweeps --name tilt_robust
# results in docs/training_robust_tilt_track.md (the 5-seed run there: --timesteps 1500000).
# Since 2026-12-18 the shipped Tilt policy comes from ppo_robust_tilt_curriculum.yaml (this
# entry at 1.5M steps plus a success-tolerance curriculum: 10 of 10 seeds succeed, against 8
# of 10 here).
default: &default
  n_timesteps: !!float 3e6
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

RodSleeve/Tilt-v0:
  <<: *default
  env_kwargs:
    # alpha_0 in [28.79, 30.79] deg (alpha_max(0.3) = 26.79 deg); tilt range [alpha_0 - 10
    # deg, alpha_0]
    alpha: 0.5373576931288214
    alpha_range: [0.5024511080889349, 0.5373576931288214]
    control_load: false
    reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0, tilt: 2.0, time: 0.5}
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
