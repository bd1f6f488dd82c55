# An A/B on the choice seeds (issue 33, session 33): does a learner with more updates per
# environment step push faster within 100k steps? This arm is robot-pusher-v2's recipe (H:
# its header gives it) with 6 gradient steps per step instead of 3, on seeds 0-1; utd3.yaml
# is H unchanged. Both run from robot-pusher-v2's study folder's demonstrations and classifier
# (copied in: the same spec, so the study reuses them), so the two arms differ in
# `gradient_steps` alone. No controls here: a choice, not a result (robot-pusher-v2's
# `constant` got 0-1% at UTD 3).
name: pusher-utd6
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
    gradient_steps: 6
seeds: [0, 1]
steps: {pusher-close: 100000}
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
