# Issue 33, more demonstrations for cloning (seed 0): bc-only with 20 000 cloning steps on
# 200 expert demonstrations, against pusher-clone-20000's 40 (0%, the clone 13 cm short of
# the object at 2000 cloning steps, a 100 000-step clone touching it but pushing it away).
# If cloning alone pushes with 200, Pusher has a regime between "cloning cannot copy it"
# and "cloning does it" for the reward to work in.
name: pusher-clone-200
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
demos_train: 200
demos_test: 10
backend: local
workers: 2
engine: sbx
overrides:
  sac:
    policy_kwargs: {net_arch: [256, 256], layer_norm: true}
    bc_weight: 5
    bc_pretrain_steps: 20000
    learning_starts: 0
