# Issue 33, a fourth Pusher probe (seed 0, for choosing): pusher-clone-rl's start (the actor
# cloned for 100 000 steps on 40 expert episodes, the one clone that reaches the object)
# with the BC term of Fetch's recipe (weight 5) kept on, so that the actor stays near the
# demonstrations while the critic learns (in pusher-clone-rl, without it, both arms lost the
# clone's reach within 2000 steps). The oracle's dense reward scaled by 10, beside
# `constant`. 20k steps, 100 test episodes.
name: pusher-clone-bc
tasks: [pusher]
algorithms: [sac]
rewards: [dense]
demo_ratio: [0.5]
demo_kinds: [expert]
controls: [constant]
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
workers: 2
engine: sbx
overrides:
  sac:
    policy_kwargs: {net_arch: [256, 256], layer_norm: true}
    bc_pretrain_steps: 100000
    learning_starts: 0
    reward_scale: 10
    bc_weight: 5
