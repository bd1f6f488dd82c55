# Issue 33, a third Pusher probe (seed 0, for choosing). The clone of 40 expert episodes
# after 100 000 cloning steps is the one policy besides the expert that reaches the object
# (its fingertips come within 4.0 cm of its centre, the object's radius is 5 cm; the
# 2000-step clones stay 11-13 cm away: experiments/pusher_reach.py), though it pushes the
# object the wrong way (final D_P 0.261 m against 0.243 at the start). So RL starts here
# from that clone, where -D_P now changes under the policy's own actions: the oracle's dense
# reward scaled by 10, a LayerNorm critic [256, 256], no BC term (Reacher's recipe: the
# reward, not the cloning, must correct the push), beside `constant`. 20k steps, 100 test
# episodes.
name: pusher-clone-rl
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
