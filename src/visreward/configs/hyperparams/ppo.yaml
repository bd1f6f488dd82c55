# PPO hyperparameters keyed by visreward task, with a default.
# Source: rl-baselines3-zoo hyperparams/ppo.yml (Pendulum-v1: n_envs 4, n_steps 1024,
# gae_lambda 0.95, gamma 0.9, n_epochs 10, learning_rate 1e-3, use_sde, sde_sample_freq 4).
default:
  policy: MlpPolicy
  n_envs: 4
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
pendulum:
  n_steps: 1024
  gamma: 0.9
  learning_rate: 0.001
  use_sde: true
  sde_sample_freq: 4
