# Issue 32, Fetch Reach screening (seeds 0-2, for choosing), session 23: the 7-expert regime
# with Nair et al.'s Q-filter on the BC term (`bc_qfilter`: a demonstration's action is
# cloned only where the critic rates it above the actor's own) and a 5000-step budget. In
# 10k-step runs of this recipe (visual sparse, seeds 0 and 1; docs/results/controls.md
# "Session 23") the curves held 80-90% from 2k to 7k steps and sagged to 50-60% by 10k,
# while `constant` with the same filter stayed at 0% from 1k on: with no signal the critic
# rates nothing above anything, and the filter lets nothing be cloned. 5000 steps sit in
# the middle of the plateau. The classifier and its demonstrations are fetch-e10's data
# (the learner takes the first 7 experts). Everything else is the packaged demonstration
# recipe (fetch-reach+demos@sbx).
name: fetch-e7-qfilter
tasks: [fetch-reach-close]
algorithms: [sac]
rewards: [visual-sparse]
demo_ratio: [0.5]
demo_kinds: [expert]
demo_episodes: 7
controls: [constant, bc-only]
overrides:
  sac:
    bc_qfilter: true
seeds: [0, 1, 2]
steps: {fetch-reach-close: 5000}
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
demos_slow: 10
demos_noisy: 40
backend: local
workers: 2
engine: sbx
