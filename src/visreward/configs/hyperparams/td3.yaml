# TD3 hyperparameters keyed by visreward task, with a default.
# Source: rl-baselines3-zoo hyperparams/td3.yml (Pendulum-v1: gamma 0.98, buffer 200000,
# noise normal 0.1, net_arch [400, 300], learning_rate 1e-3; MuJoCo: noise 0.1).
default:
  policy: MlpPolicy
  learning_rate: 0.001
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  action_noise: normal
  action_noise_std: 0.1
  policy_kwargs: {net_arch: [400, 300]}
pendulum:
  gamma: 0.98
  buffer_size: 200000
reacher:
  learning_starts: 5000
pusher:
  learning_starts: 5000
fetch-reach:
  gamma: 0.95
