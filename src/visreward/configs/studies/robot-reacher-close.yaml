# The robot study's Reacher part through the view that it needs (issue 25): robot-reacher's
# recipe (SAC on SBX with the tuned Reacher entry; half of every batch from the 40 expert
# and 40 noisy-expert training episodes; the packaged `reacher+demos@sbx` entry: LayerNorm
# critic, BC weight 5), seen through `reacher-close`.
#
# View: reacher-close, the top-down camera following the target from 0.2 m with the target
# drawn through the arm (about 9.6 px per cm, against 3.1 for the paper's `reacher`). Through
# `reacher` (configs/studies/robot-reacher.yaml) the visual reward taught Reacher (53.7%)
# but its classifier agreed with the oracle on only 85-88% of the visited states: the
# policies hover at the 1 cm threshold, which 3 px per cm cannot resolve. A probe through
# this view (seed 0, docs/results/robot/reacher-close/README.md) agreed on 98%.
# Rewards: visual-sparse with and without demonstrations, and dense as the oracle's
# reference. Cut for time: the oracle's sparse reward (its runs do not render, so they are
# robot-reacher's runs again: 62.3% with demonstrations, 0% without), visual-dense and TD3.
#
# Seeds 1-3 (the tuning and the probe used seed 0); budget 10k steps, as robot-reacher.
name: robot-reacher-close
tasks: [reacher-close]
algorithms: [sac]
rewards: [visual-sparse, dense]
demo_ratio: [0.5, 0]
demo_rewards: [visual-sparse]
demo_kinds: [expert, noisy-expert]
seeds: [1, 2, 3]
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
