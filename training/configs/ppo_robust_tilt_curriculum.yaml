# The robust Tilt config with a success-tolerance curriculum (issue 13, 2026-12-18): the robust
# Tilt config (training/configs/ppo_robust_tilt.yaml: tilts alpha_0 in [alpha_max + 2,
# alpha_max + 4] deg where no constant tilt restabilizes, damping 0.04..0.06, an action delay
# of 0 or 1 control step drawn per episode, 0.01 lbar of position noise, fixed substeps) at
# 1.5M steps, with the Restabilize curriculum's loosened success test for the first 30% of
# the steps (settle_tol 0.2 and straight_tol 0.05 up to 10%, settle_tol 0.05 up to 20%, 0.025
# up to 30%; then the true task, settle_tol and straight_tol 0.01; validation and the best
# model always on the true task). Without it one seed in five never finds the
# lower-the-tilt-then-raise schedule (it times out in every episode). Run it with
#   rodsleeve sweep --env RodSleeve/Tilt-v0 --config training/configs/ppo_robust_tilt_curriculum.yaml \
#       --seeds 0-4 --num-cpus 2 --cpus-per-trial 1 --eval-delays 0,1 --out sweeps --name tilt_cur
# results in docs/training_robust_tilt_track.md ("A success-tolerance curriculum for Tilt").
default: &default
  n_timesteps: !!float 1.5e6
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
  RodSleeve/Tilt-v0:
    curriculum:
      - {until: 0.1, env_kwargs: {settle_tol: 0.2, straight_tol: 0.05}}
      - {until: 0.2, env_kwargs: {settle_tol: 0.05}}
      - {until: 0.3, env_kwargs: {settle_tol: 0.025}}
