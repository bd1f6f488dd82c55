# Issue 33, pusher-probe.yaml at 50k steps (seed 0, for choosing): the oracle's dense
# reward with 40 expert demonstrations under the Fetch recipe, beside `constant`; a curve
# point every 5000 steps. Its bc-only control is pusher-probe.yaml's (the same clone).
name: pusher-probe-50k
tasks: [pusher]
algorithms: [sac]
rewards: [dense]
demo_ratio: [0.5]
demo_kinds: [expert]
controls: [constant]
seeds: [0]
steps: {pusher: 50000}
eval_episodes: 100
curve_every: 5000
curve_episodes: 10
checkpoint_every: 25000
classifiers: []
reward_classifiers: []
demos_train: 40
demos_test: 10
backend: local
workers: 2
engine: sbx
overrides:
  sac:
    policy_kwargs: {net_arch: [256, 256], layer_norm: true}
    bc_weight: 5
    bc_pretrain_steps: 2000
    learning_starts: 0
