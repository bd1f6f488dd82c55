# Issue 32, regime screening on Reacher (seeds 0-2, for choosing): imperfect demonstrations
# only. The classifier is reacher-e10's (the same training demonstrations: 10 expert, 10
# random, 10 wander, 40 noisy-expert episodes); the learner takes the 40 noisy-expert
# episodes and no perfect expert. Arms: visual-sparse with demonstrations in the learner,
# and the controls `constant` (the same recipe, -1 on every step) and `bc-only` (the
# recipe's cloned actor, no RL step). Everything else is robot-reacher-close-v2's.
name: reacher-noisy
tasks: [reacher-close]
algorithms: [sac]
rewards: [visual-sparse]
demo_ratio: [0.5]
demo_kinds: [noisy-expert]
controls: [constant, bc-only]
seeds: [0, 1, 2]
steps: {reacher-close: 10000}
eval_episodes: 100
curve_every: 1000
curve_episodes: 10
checkpoint_every: 5000
classifiers: [tcnn]
reward_classifiers: [tcnn]
classifier_train: {epochs: 3}
demos_train: 10
demos_test: 10
demos_random: 10
demos_wander: 10
demos_noisy: 40
backend: local
workers: 1
engine: sbx
