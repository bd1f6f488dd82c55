# Issue 34: the tuned Fetch entry (fetch-reach SAC: [400, 300], batch 512) against the same
# entry with [256, 256] networks at batch 256, a third of its update's arithmetic
# (benchmarks/update_cost.py), on the tuning's own setting: the oracle's dense reward,
# 20k steps, 100 test episodes, seeds 0-2 (for choosing). This file is the new arm; the
# old arm is the same with --override 'overrides={}' (its packaged entry).
name: fetch-oracle-256
tasks: [fetch-reach]
algorithms: [sac]
rewards: [dense]
seeds: [0, 1, 2]
steps: {fetch-reach: 20000}
eval_episodes: 100
curve_every: 2000
curve_episodes: 10
checkpoint_every: 10000
classifiers: []  # oracle rewards only: no classifier, two demonstrations the stage requires
reward_classifiers: []
demos_train: 2
demos_test: 2
backend: local
workers: 2
engine: sbx
overrides:
  sac: {policy_kwargs: {net_arch: [256, 256]}, batch_size: 256}
