# An A/B on the choice seeds (issue 33, session 34): a learner that learns more per update,
# at no cost in time per step. This arm is H at 3 updates per step (../pusher-utd/utd3.yaml,
# robot-pusher-v2's recipe) with one change: the critic fitted to the demonstrations for
# 20 000 updates after the clone (critic_pretrain_steps, session 25), before RL.
# It runs from the pusher-utd3 study folder's demonstrations and classifier (copied in: the
# same spec, so the study reuses them), so it differs from utd3.yaml's seed-0 run (38%) in
# that one key. No controls here: a choice, not a result.
name: pusher-cpre20k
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
    critic_pretrain_steps: 20000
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
