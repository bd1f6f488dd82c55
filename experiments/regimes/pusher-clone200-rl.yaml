# Issue 33, a sixth Pusher probe (seed 0, for choosing): RL from the 100 000-step clone of
# 200 expert demonstrations, the first learner that pushes the object towards the goal
# (D_P 0.243 -> 0.188 m on average, 1% success; docs/results/pusher.md). Fetch's recipe
# (LayerNorm critic [256, 256], BC weight 5, learning_starts 0), the oracle's dense reward
# scaled by 10, beside `constant`. The demonstrations are pusher-clone-200's (copy its
# studies/pusher-clone-200/demos/ in to skip recording them). 20k steps, 100 test episodes.
name: pusher-clone200-rl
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
demos_train: 200
demos_test: 10
backend: local
workers: 2
engine: sbx
overrides:
  sac:
    policy_kwargs: {net_arch: [256, 256], layer_norm: true}
    bc_weight: 5
    bc_pretrain_steps: 100000
    learning_starts: 0
    reward_scale: 10
