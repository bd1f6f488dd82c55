# SAC hyperparameters keyed by visreward task, with a default.
# Sources: rl-baselines3-zoo hyperparams/sac.yml (Pendulum-v1: learning_rate 1e-3;
# MuJoCo envs: learning_starts 10000, defaults otherwise). Budgets are set by the run.
default:
  policy: MlpPolicy
  learning_rate: 0.0003
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
pendulum:
  learning_rate: 0.001
  learning_starts: 1000
reacher:
  learning_starts: 5000
pusher:
  learning_starts: 5000
fetch-reach:
  learning_starts: 1000
  gamma: 0.95
