# An A/B on the choice seeds (issue 33, session 36): does a shorter horizon make each update
# count for more? This arm is dr025.yaml (a quarter of each batch from the demonstrations,
# 3 updates per step) with gamma 0.98 instead of 0.99 (a horizon of about 50 steps instead
# of 100; the push takes about 60), on the pusher-utd3 study folder's demonstrations and
# classifier (copied in). No controls here: a choice, not a result.
name: pusher-dr025-g098
tasks: [pusher-close]
algorithms: [sac]
rewards: [visual-dense]
demo_ratio: [0.25]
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
    gamma: 0.98
seeds: [0]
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
workers: 1
engine: sbx
