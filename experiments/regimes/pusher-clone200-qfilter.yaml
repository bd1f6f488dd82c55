# Issue 33, Pusher probe 7 (seed 0, choosing), session 23: probe 6 (pusher-clone200-rl.yaml:
# RL from the 200-demonstration, 100k-step clone, BC weight 5, oracle dense x10: 0%, the
# push lost within 2000 RL steps) with the BC term Q-filtered (`bc_qfilter`, Nair et al.
# 2018), the lever that found Fetch's regime in session 23 (docs/results/controls.md): a
# demonstration's action is cloned only where the critic rates it above the actor's own,
# so where -D_P rates the demonstrations' pushes above the actor's actions the BC term
# keeps holding them. Everything else is probe 6's.
name: pusher-clone200-qfilter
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
demos_train: 200
demos_test: 10
backend: local
workers: 2
engine: sbx
overrides:
  sac:
    policy_kwargs: {net_arch: [256, 256], layer_norm: true}
    bc_weight: 5
    bc_qfilter: true
    bc_pretrain_steps: 100000
    learning_starts: 0
    reward_scale: 10
