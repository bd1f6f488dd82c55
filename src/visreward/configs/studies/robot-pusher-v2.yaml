# The robot study's Pusher part, second recipe (issue 33, Deliver 4). The task:
# `pusher-close`, the registered Pusher (Gymnasium's Pusher-v5: the same arm, object, goal,
# reward and 1 cm threshold) seen through the camera chosen for its classifier
# (docs/results/pusher.md, "A view for the classifier"). The learner gets 200 demonstrations
# of the scripted expert held to its wrist's corner +1 (`expert_options`): demonstrations a
# clone does not copy (the one-corner clone alone 4% on seed 0). The classifier (T-CNN, 3
# epochs) trains on those 200 and 10 random, 10 wander and 40 noisy-expert episodes.
# The recipe is H's of docs/results/pusher.md (sessions 29-31), chosen on seeds 0-1: F's
# recipe of `robot-pusher` (SAC on SBX, a LayerNorm [256, 256] critic, half of every batch
# from the demonstrations, an actor cloned for 100k steps, the BC term of weight 5
# unfiltered, SAC's entropy coefficient fixed at 0.001, training episodes started with
# chance 0.75 at step 1-40 of a successful demonstration) on the one-corner demonstrations,
# with 3 gradient steps per environment step, 100k steps. On seeds 0 / 1 the visual dense
# reward got 64 / 34% on 100 test episodes; its `constant` 1% (seed 0); the one-corner
# clone (`bc-only`) 4% (seed 0). Against it on seed 0: one update per step 20%,
# exploration noise 0.1 33% (with 3 updates per step 47%), 5-step returns 13%.
#
# Arms: visual-dense (2P - 1), beside `constant` (the same recipe, -1 on every step) and
# `bc-only` (the cloned actor, no RL step). Seeds 7-9: no choice used them. A seed's three
# arms take about 95 min on the 2 cores, so the study runs in three parts of one seed each,
# into one folder: --override 'seeds=[7]', then 'seeds=[7, 8]', then the preset's
# [7, 8, 9] (a finished run is kept, so each part runs only its new seed). A checkpoint
# every 10k steps: a part stopped midway goes on from it when run again.
name: robot-pusher-v2
tasks: [pusher-close]
algorithms: [sac]
rewards: [visual-dense]
demo_ratio: [0.5]
demo_kinds: [expert]
controls: [constant, bc-only]
expert_options: {pusher-close: {corner: 1}}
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
    gradient_steps: 3
seeds: [7, 8, 9]
steps: {pusher-close: 100000}
eval_episodes: 100
curve_every: 25000
curve_episodes: 20
checkpoint_every: 10000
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
