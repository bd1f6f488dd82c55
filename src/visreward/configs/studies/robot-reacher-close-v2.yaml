# robot-reacher-close again, with the Reacher demonstration recipe of session 18 (issue 25):
# the packaged `reacher+demos@sbx` entry is now a LayerNorm critic, an actor initialised by
# 2000 steps of behaviour cloning on the demonstrations (`bc_pretrain_steps`) that acts
# from the first step (`learning_starts: 0`), and no BC term. robot-reacher-close ran the
# previous entry (BC weight 5, no cloned actor): 57.3% with demonstrations.
#
# Seeds 4-6: the A/B runs that chose the recipe used seeds 0-2, and the tuning seed 0.
# Everything else is robot-reacher-close's: view reacher-close, 10k steps, 100 test
# episodes. Unlike robot-reacher-close, every reward arm of issue 25 runs, each with and
# without demonstrations: the dense and sparse oracles, visual-sparse and visual-dense.
# Cut: TD3 (it does not reach 80% on Reacher with the oracle: docs/results/demos-in-learner.md).
name: robot-reacher-close-v2
tasks: [reacher-close]
algorithms: [sac]
rewards: [dense, sparse, visual-dense, visual-sparse]
demo_ratio: [0.5, 0]
demo_kinds: [expert, noisy-expert]
seeds: [4, 5, 6]
steps: {reacher-close: 10000}
eval_episodes: 100
curve_every: 1000
curve_episodes: 10
checkpoint_every: 5000
classifiers: [tcnn]
reward_classifiers: [tcnn]
classifier_train: {epochs: 3}
demos_train: 40
demos_test: 10
demos_random: 10
demos_wander: 10
demos_noisy: 40
backend: local
workers: 2
engine: sbx
