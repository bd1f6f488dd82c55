# robot-fetch-close again, with the Fetch demonstration recipe of session 18 (issue 25):
# the packaged `fetch-reach+demos@sbx` entry keeps its LayerNorm critic and BC term of
# weight 5 and adds an actor initialised by 2000 steps of behaviour cloning on the
# demonstrations (`bc_pretrain_steps`) that acts from the first step (`learning_starts:
# 0`). robot-fetch-close ran the previous entry (no cloned actor): 85.7% with
# demonstrations.
# Its stored results (docs/results/robot/fetch-close-v2/) ran the entry's [400, 300]
# networks and batch 512; since session 20 the entry has [256, 256] and batch 256
# (superseded.json there), so a rerun of this preset redoes its demonstration runs.
#
# Seeds 4-6: the A/B runs that chose the recipe used seeds 0-2, and the tuning seed 0.
# Everything else is robot-fetch-close's: view fetch-reach-close, its classifier trained
# with noisy-expert episodes too, 10k steps, 100 test episodes. Rewards: visual-sparse
# and visual-dense, each with and without demonstrations. Cut for time: the dense oracle
# (robot-fetch's 30.0% at 10k; the tuned entry 82% at 20k), the oracle's sparse reward
# (the A/B's 98.3% with demonstrations, 0% without: docs/results/demos-in-learner.md) and
# TD3 (robot-fetch's header).
name: robot-fetch-close-v2
tasks: [fetch-reach-close]
algorithms: [sac]
rewards: [visual-dense, visual-sparse]
demo_ratio: [0.5, 0]
seeds: [4, 5, 6]
steps: {fetch-reach-close: 10000}
eval_episodes: 100
curve_every: 1000
curve_episodes: 10
checkpoint_every: 5000
# The classifier stage, since session 21 (issue 34): the stride-4 T-CNN, 2 epochs, precise
# BatchNorm over 2048 of the training frames, demonstrations recorded on both workers:
# 83.1 s against 277.7 s at bba8988 (T-CNN, 3 epochs, one process), Table 2 on the 10 test
# episodes 0.999 / 0.999 / 1.000 / 0.9995 / 1.000 against 1.000 on every metric
# (benchmarks/classifier_stage.py --base bba8988; docs/results/speed.md). Its stored
# results were made with the T-CNN, 3 epochs: a rerun retrains the classifier and redoes
# the visual runs.
classifiers: [tcnn-s4]
reward_classifiers: [tcnn-s4]
classifier_train: {epochs: 2, precise_bn_frames: 2048}
demos_train: 40
demos_test: 10
demos_random: 10
demos_wander: 10
demos_slow: 10
demos_noisy: 40
backend: local
workers: 2
engine: sbx
