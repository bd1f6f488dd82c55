# PPO search space of `visreward tune` (format: README.md beside this file).
learning_rate: {type: float, low: 1.0e-5, high: 3.0e-3, log: true}
n_steps: {type: categorical, choices: [256, 512, 1024, 2048]}
batch_size: {type: categorical, choices: [32, 64, 128, 256]}
n_epochs: {type: categorical, choices: [5, 10, 20]}
gamma: {type: categorical, choices: [0.9, 0.95, 0.98, 0.99]}
gae_lambda: {type: categorical, choices: [0.9, 0.95, 0.98, 1.0]}
clip_range: {type: categorical, choices: [0.1, 0.2, 0.3]}
ent_coef: {type: float, low: 1.0e-8, high: 0.1, log: true}
net_arch: {type: categorical, choices: {small: [64, 64], medium: [256, 256]}}
reward_scale: {type: categorical, choices: [1, 5, 10]}
