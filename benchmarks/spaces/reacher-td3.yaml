# The narrowed TD3 space of the Reacher tuning (README, "Measured: TD3 on Reacher"): it keeps
# the per-step cost ([400, 300], one gradient step per step), after the SAC tuning found
# the learning rate, gamma and reward scale carried Reacher.
# Format: src/visreward/configs/hyperparams/search/README.md
learning_rate: {type: float, low: 3.0e-4, high: 3.0e-3, log: true}
batch_size: {type: categorical, choices: [128, 256]}
gamma: {type: categorical, choices: [0.9, 0.95, 0.98]}
tau: {type: categorical, choices: [0.005, 0.02]}
learning_starts: {type: categorical, choices: [1000, 5000]}
action_noise_std: {type: float, low: 0.05, high: 0.3}
reward_scale: {type: categorical, choices: [1, 5, 10, 20]}
