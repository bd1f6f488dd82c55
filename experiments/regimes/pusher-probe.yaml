# Issue 33, a first probe on Pusher with the corner-push expert (seed 0, for choosing): the
# oracle's dense reward with 40 expert demonstrations in the learner, under the Fetch
# demonstration recipe (LayerNorm critic, BC term of weight 5, an actor cloned for 2000
# steps that acts from the first step), beside the controls `constant` (the same recipe,
# -1 on every step) and `bc-only` (the cloned actor, no RL step). 20k steps, 100 test
# episodes. Pusher has no `+demos` entry yet: the recipe is given as overrides.
name: pusher-probe
tasks: [pusher]
algorithms: [sac]
rewards: [dense]
demo_ratio: [0.5]
demo_kinds: [expert]
controls: [constant, bc-only]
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
    bc_weight: 5
    bc_pretrain_steps: 2000
    learning_starts: 0
