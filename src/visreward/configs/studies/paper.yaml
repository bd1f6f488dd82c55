# The paper's full study: 4 tasks x 4 algorithms x 4 rewards x 5 seeds = 320 runs at 2M
# (Pendulum) and 10M (others) steps, 1000 test episodes. Months of CPU: run it on a Ray
# cluster (visreward study run paper --backend ray --address auto).
# Pusher is the registered task `pusher`: Gymnasium's Pusher-v5 as the paper ran it, its
# camera, and the paper's text's 1 cm threshold (the authors' code registers 0.005 m;
# docs/results/tasks.md says why 1 cm). No variant: the measured physics allows the push
# within 100 steps, and the scripted expert succeeds in 95% of training seeds.
name: paper
tasks: [pendulum, reacher, pusher, fetch-reach]
algorithms: [ddpg, td3, sac, ppo]
rewards: [dense, sparse, visual-dense, visual-sparse]
seeds: [0, 1, 2, 3, 4]
steps: {pendulum: 2000000, reacher: 10000000, pusher: 10000000, fetch-reach: 10000000}
eval_episodes: 1000
curve_every: 50000
curve_episodes: 10
checkpoint_every: 100000
classifiers: [cnn, tcnn, fast]
reward_classifiers: [tcnn]
demos_train: 10
demos_test: 10
backend: ray
workers: 1
resources: {num_cpus: 1, num_gpus: 0}
max_retries: 3
# SBX (JAX): 1.2-2.2x SB3's steps/s for DDPG, TD3 and SAC, and 1.1-5x for PPO once its
# one-off compilation (3-12 s a run) is amortised over 2M-10M steps (benchmarks/engines.py):
# about 40% less CPU time for the same 320 runs.
engine: sbx
