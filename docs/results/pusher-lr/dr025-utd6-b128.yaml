# An A/B on the choice seeds (issue 33, session 35): 6 updates per step at half the batch,
# the same number of rows per step (and about the same compute) as dr025.yaml's 3 updates
# of 256. This arm is dr025.yaml with gradient_steps 6 and batch_size 128 (a quarter of
# each batch, 32 rows, from the demonstrations), on the pusher-utd3 study folder's
# demonstrations and classifier (copied in). Does UTD 6's gain on seed 0 (58% against 38%,
# pusher-utd/) come from more updates or from more rows? No controls here: a choice.
name: pusher-dr025-utd6-b128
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
    batch_size: 128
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
