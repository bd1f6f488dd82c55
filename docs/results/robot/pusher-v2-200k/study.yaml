# A diagnostic beside robot-pusher-v2 (issue 33, session 32): is the 100k-step budget what
# keeps H's recipe under 80%? The visual dense runs of seeds 8 and 9 continued from their
# final (100k) checkpoint to 200k steps, in a copy of the study folder (the study's
# "continue" state: a run finished at fewer steps resumes from its last checkpoint, its old
# result kept aside). Everything else is robot-pusher-v2's (its header gives the recipe).
# Beyond the issue's budget (at most 100k steps): it measures the learning curve's shape,
# not a result for the acceptance. No controls: `constant` at 100k got 0% on both seeds.
name: robot-pusher-v2-200k
tasks: [pusher-close]
algorithms: [sac]
rewards: [visual-dense]
demo_ratio: [0.5]
demo_kinds: [expert]
controls: []
expert_options: {pusher-close: {corner: 1}}
overrides:
  sac:
    policy_kwargs: {net_arch: [256, 256], layer_norm: true}
    bc_weight: 5
    bc_qfilter: false
    bc_pretrain_steps: 100000
    learning_starts: 0
    ent_coef: 0.001
    demo_start_share: 0.75
    demo_start_latest: 40
    gradient_steps: 3
seeds: [8, 9]
steps: {pusher-close: 200000}
eval_episodes: 100
curve_every: 25000
curve_episodes: 20
checkpoint_every: 10000
classifiers: [tcnn]
reward_classifiers: [tcnn]
classifier_train: {epochs: 3}
demos_train: 200
demos_test: 10
demos_random: 10
demos_wander: 10
demos_noisy: 40
backend: local
workers: 2
engine: sbx
