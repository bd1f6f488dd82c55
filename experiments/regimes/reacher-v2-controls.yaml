# Issue 32: the controls of robot-reacher-close-v2, on its seeds 4-6, so that they pair
# with its stored runs (docs/results/robot/reacher-close-v2). The same training
# demonstrations (40 expert, 10 random, 10 wander, 40 noisy-expert; the learner takes the
# expert and noisy-expert episodes, as v2's did) and the same packaged recipe; a study of
# the controls alone: `constant` (-1 on every step) and `bc-only` (the cloned actor, no RL
# step). No classifier: nothing here reads one.
name: reacher-v2-controls
tasks: [reacher-close]
algorithms: [sac]
rewards: []
classifiers: []
demo_ratio: [0.5]
demo_kinds: [expert, noisy-expert]
controls: [constant, bc-only]
seeds: [4, 5, 6]
steps: {reacher-close: 10000}
eval_episodes: 100
curve_every: 1000
curve_episodes: 10
checkpoint_every: 5000
demos_train: 40
demos_test: 10
demos_random: 10
demos_wander: 10
demos_noisy: 40
backend: local
workers: 1
engine: sbx
