# The paper's grid shape (4 tasks x 4 algorithms x 4 rewards) with 2 seeds at budgets that
# fit <= 8 hours on a 2-core machine with 2 workers. Cost model measured here (1 torch
# thread per worker): SAC/TD3/DDPG ~85 steps/s (visual ~75), PPO ~800 steps/s, so a task
# with S steps costs ~0.29 S worker-seconds over its 32 runs; 2 workers x 8 h = 57,600
# worker-seconds allow ~180k steps summed over the four tasks. The first 8 Pendulum runs
# took ~4.5 min each on a worker (20k steps plus evaluation), which put the original
# 50k/60k/50k MuJoCo budgets at ~8.3 h; they were cut to 40k/45k/40k (~6.7 h estimated). Pendulum: SAC's learning
# curve reaches 100% oracle success from 5k dense steps, so 20k leave room for the harder
# rewards; the rest goes to the MuJoCo tasks, which stay short of the paper's 10M (expect
# low success at the 1 cm threshold). 5 random-action and 10 noisy-expert episodes join the
# expert demos (see the README: classifiers trained on expert demos alone are fooled or
# degenerate).
name: reduced
tasks: [pendulum, reacher, pusher, fetch-reach]
algorithms: [ddpg, td3, sac, ppo]
rewards: [dense, sparse, visual-dense, visual-sparse]
seeds: [0, 1]
steps: {pendulum: 20000, reacher: 40000, pusher: 45000, fetch-reach: 40000}
eval_episodes: 100
curve_every: 5000
curve_episodes: 5
checkpoint_every: 10000
classifiers: [cnn, tcnn, fast]
reward_classifiers: [tcnn]
demos_train: 10
demos_test: 10
demos_random: 5
demos_noisy: 10
backend: local
workers: 2
