# Issue 33, the Pusher probe's cloning control alone (seed 0): bc-only with 100000 cloning steps
# on the 40 expert demonstrations of experiments/regimes/pusher-probe.yaml (the same
# demonstrations: copy its studies/pusher-probe/demos/ in to skip recording them).
name: pusher-clone-100000
tasks: [pusher]
algorithms: [sac]
rewards: []
demo_ratio: [0.5]
demo_kinds: [expert]
controls: [bc-only]
seeds: [0]
steps: {pusher: 20000}
eval_episodes: 100
curve_every: 2000
curve_episodes: 10
checkpoint_every: 10000
classifiers: []
reward_classifiers: []
demos_train: 40
demos_test: 10
backend: local
workers: 1
engine: sbx
overrides:
  sac:
    policy_kwargs: {net_arch: [256, 256], layer_norm: true}
    bc_weight: 5
    bc_pretrain_steps: 100000
    learning_starts: 0
