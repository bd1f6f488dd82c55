# An A/B on the choice seeds (issue 33, session 35): does a smaller demonstration share
# than dr025.yaml's quarter gain more? This arm is dr025.yaml with demo_ratio 0.1 (a tenth
# of each batch from the demonstrations; the online rows get 2.7 updates per step), on the
# pusher-utd3 study folder's demonstrations and classifier (copied in). No controls here:
# a choice, not a result.
name: pusher-dr010
tasks: [pusher-close]
algorithms: [sac]
rewards: [visual-dense]
demo_ratio: [0.1]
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
