# Issue 33, a second Pusher probe (seed 0, for choosing): the learner takes 40 noisy-expert
# episodes and no perfect expert (the regime that let the reward teach Reacher, and the
# demonstrations' noise shows the corrections that cloning 40 expert episodes lacked), under
# Reacher's demonstration recipe (LayerNorm critic [256, 256], an actor cloned for 2000
# steps that acts from the first step, no BC term) with the oracle's dense reward scaled by
# 10 (as Fetch's entry scales its own), beside the controls `constant` and `bc-only`. Through
# pusher-close, so that the same demonstrations serve its visual runs. 20k steps, 100 test
# episodes.
name: pusher-noisy
tasks: [pusher-close]
algorithms: [sac]
rewards: [dense]
demo_ratio: [0.5]
demo_kinds: [noisy-expert]
controls: [constant, bc-only]
seeds: [0]
steps: {pusher-close: 20000}
eval_episodes: 100
curve_every: 2000
curve_episodes: 10
checkpoint_every: 10000
classifiers: []
reward_classifiers: []
demos_train: 10
demos_noisy: 40
demos_test: 10
backend: local
workers: 2
engine: sbx
overrides:
  sac:
    policy_kwargs: {net_arch: [256, 256], layer_norm: true}
    bc_pretrain_steps: 2000
    learning_starts: 0
    reward_scale: 10
