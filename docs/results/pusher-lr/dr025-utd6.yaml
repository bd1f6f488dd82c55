# An A/B on the choice seeds (issue 33, session 35): the two levers that each lifted H on
# seed 0 (6 updates per step: 58%, pusher-utd/; a quarter of each batch from the
# demonstrations: 53%, dr025.yaml), together. This arm is dr025.yaml with
# gradient_steps 6 instead of 3 (so the online rows get 4.5 updates per step), on the
# pusher-utd3 study folder's demonstrations and classifier (copied in). It costs about 1.7
# times H's time per step. No controls here: a choice, not a result.
name: pusher-dr025-utd6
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
    gradient_steps: 6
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
