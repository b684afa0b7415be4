# The robust Track config of issue 13 (rl-zoo3 layout, as training/configs/ppo.yaml): the
# shipped Track entry (fast references, period 4..6 T0; damping 0.04..0.06; gamma 0.99) plus
# one step of action latency drawn per episode (0 or 1 control step, 0.05 T0) and 0.01 lbar
# of noise on the measured positions, so that the agent holds under latency and noise (the
# shipped entry's agent is ejected in every episode at one step of delay). Trained on the
# fixed-substep modal model (time_tol 0, as ppo_robust.yaml); evaluated on the default
# model and on model="reference". Run it on 5 seeds with
#   rodsleeve sweep --env RodSleeve/Track-v0 --config training/configs/ppo_robust_track.yaml \
#       --seeds 0-4 --num-cpus 1 --cpus-per-trial 1 --out sweeps --name track_robust
# results in docs/training_robust_tilt_track.md (the shipped track.npz: seed 0 of the 5-seed run at
# the config's 5M steps, --eval-delays 0,1 --name track_5M; an earlier run at --timesteps 2000000).
default: &default
  n_timesteps: !!float 5e6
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

RodSleeve/Track-v0:
  <<: *default
  gamma: 0.99
  env_kwargs:
    reference_period: [4.0, 6.0]
    reward_weights: {failure: 100.0}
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
