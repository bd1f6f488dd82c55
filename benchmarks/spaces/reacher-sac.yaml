# The narrowed SAC space that tuned the packaged Reacher entry (configs/hyperparams/sac.yaml):
# the per-step cost is kept ([256, 256], one gradient step per step).
# Format: src/visreward/configs/hyperparams/search/README.md
learning_rate: {type: float, low: 1.0e-4, high: 3.0e-3, log: true}
batch_size: {type: categorical, choices: [128, 256]}
gamma: {type: categorical, choices: [0.9, 0.95, 0.98, 0.99]}
tau: {type: categorical, choices: [0.005, 0.02, 0.05]}
learning_starts: {type: categorical, choices: [1000, 5000]}
reward_scale: {type: categorical, choices: [1, 5, 10, 20]}
