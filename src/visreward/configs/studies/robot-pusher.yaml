# The robot study's Pusher part (issue 33, Deliver 4). The task: `pusher-close`, the
# registered Pusher (Gymnasium's Pusher-v5: the same arm, object, goal, reward and 1 cm
# threshold) seen through the camera chosen for its classifier (docs/results/pusher.md,
# "A view for the classifier"). The learner gets 200 expert demonstrations (the scripted
# expert, free to choose its wrist's corner: demonstrations a clone does not copy, the
# cloned actor alone 1% on seeds 0-1). The classifier (T-CNN, 3 epochs) trains on those 200
# and 10 random, 10 wander and 40 noisy-expert episodes. The recipe is F's of
# docs/results/pusher.md (sessions 26-27), chosen on seeds 0-2: SAC on SBX, a LayerNorm
# [256, 256] critic, half of every batch from the demonstrations, an actor cloned for 100k
# steps, the BC term of weight 5 unfiltered, SAC's entropy coefficient fixed at 0.001, and
# training episodes started with chance 0.75 at step 1-40 of a successful demonstration
# (`demo_start_share`, `demo_start_latest`), 100k steps. On seeds 0-2 the visual dense
# reward got 14 / 15 / 12% on 100 test episodes, `constant` 0 / 2 / 0%, `bc-only` 1 / 1%.
#
# Arms: visual-dense (2P - 1), beside `constant` (the same recipe, -1 on every step) and
# `bc-only` (the cloned actor, no RL step). Seeds 7-9: no choice used them. Measured
# 2026-12-24: 2 h 17 min on the 2 cores (demonstrations 2 min, the classifier 6.6 min, 6 runs
# of 100k steps at 36-44 min each two at a time, 3 clones of 4.5 min); visual dense 15.0%
# (10 / 21 / 14%), `constant` 0.3%, `bc-only` 2.0% (docs/results/robot/pusher/).
name: robot-pusher
tasks: [pusher-close]
algorithms: [sac]
rewards: [visual-dense]
demo_ratio: [0.5]
demo_kinds: [expert]
controls: [constant, bc-only]
overrides:
  sac:
    policy_kwargs: {net_arch: [256, 256], layer_norm: true}
    bc_weight: 5
    bc_qfilter: false
    bc_pretrain_steps: 100000
    learning_starts: 0
    ent_coef: 0.001
    demo_start_share: 0.75
    demo_start_latest: 40
seeds: [7, 8, 9]
steps: {pusher-close: 100000}
eval_episodes: 100
curve_every: 25000
curve_episodes: 20
checkpoint_every: 100000
classifiers: [tcnn]
reward_classifiers: [tcnn]
classifier_train: {epochs: 3}
demos_train: 200
demos_test: 10
demos_random: 10
demos_wander: 10
demos_noisy: 40
backend: local
workers: 2
engine: sbx
