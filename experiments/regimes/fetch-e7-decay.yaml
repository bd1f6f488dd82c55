# Issue 32, Fetch Reach screening (seeds 0-2, for choosing): the 7-expert regime, where the
# clone alone stays under 50% (bc-only 23 / 58 / 19% with these networks,
# docs/results/controls.md), with the BC term's weight decaying linearly from 5 to 0 over
# the first 5000 of 10 000 steps (`bc_decay_steps`). In session 20 the `constant` arm kept
# pace with visual-sparse (55% against 49%, seed 0) because the BC term went on cloning the
# 7 episodes at every update; with the weight at 0 after step 5000, what the actor learns
# there comes from the critic alone, so a reward that teaches should now pull away from
# `constant`. The classifier and its demonstrations are fetch-e10's (10 expert, 10 random,
# 10 wander, 10 slow-expert and 40 noisy-expert episodes; the learner takes the first 7
# experts). Everything else is the packaged demonstration recipe (fetch-reach+demos@sbx).
name: fetch-e7-decay
tasks: [fetch-reach-close]
algorithms: [sac]
rewards: [visual-sparse]
demo_ratio: [0.5]
demo_kinds: [expert]
demo_episodes: 7
controls: [constant]
overrides: {sac: {bc_decay_steps: 5000}}
seeds: [0, 1, 2]
steps: {fetch-reach-close: 10000}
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
