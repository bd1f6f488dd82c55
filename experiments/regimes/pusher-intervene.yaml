# Issue 33, a fifth Pusher probe (seed 0, for choosing): interventions as in HIL-SERL. In
# every second of the first 100 training episodes (of 200 in 20k steps) the scripted expert
# takes over after the policy's first 20 steps and pushes to the episode's end; its steps
# join the demonstrations, so the learner sees the object pushed from states its own policy
# reached (probes 1-4: no policy but a 100k-step clone reaches the object). Fetch's
# demonstration recipe (LayerNorm critic [256, 256], BC weight 5, an actor cloned for 2000
# steps that acts from the first step), the oracle's dense reward scaled by 10, beside
# `constant` with the same interventions. 40 expert demonstrations, 20k steps, 100 test
# episodes (never intervened).
name: pusher-intervene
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
    bc_weight: 5
    bc_pretrain_steps: 2000
    learning_starts: 0
    reward_scale: 10
    intervene_episodes: 100
    intervene_share: 0.5
    intervene_after: 20
