# DDPG search space of `visreward tune` (format: README.md beside this file).
learning_rate: {type: float, low: 1.0e-5, high: 3.0e-3, log: true}
batch_size: {type: categorical, choices: [64, 128, 256, 512]}
gamma: {type: categorical, choices: [0.9, 0.95, 0.98, 0.99]}
tau: {type: categorical, choices: [0.005, 0.01, 0.02, 0.05]}
train_freq: {type: categorical, choices: [1, 2, 4, 8], also: [gradient_steps]}
net_arch: {type: categorical, choices: {small: [64, 64], medium: [256, 256], big: [400, 300]}}
learning_starts: {type: categorical, choices: [100, 1000, 5000]}
action_noise: {type: categorical, choices: [normal, ou]}
action_noise_std: {type: float, low: 0.05, high: 0.5}
reward_scale: {type: categorical, choices: [1, 5, 10, 20]}
