# Issue 32, Fetch Reach screening (seeds 0-2, for choosing), session 23: the 7-expert regime
# with the BC term decaying to 0 at step 5000 (as fetch-e7-decay.yaml) and a pessimistic
# critic: an ensemble of 5 LayerNorm critics whose minimum is both the target and the
# actor's objective (SBX's SAC takes the minimum over all `n_critics`; RLPD and REDQ use
# ensembles so that the actor cannot climb the errors of one critic). In session 22 every
# arm, the oracle's dense reward included, collapsed within 1000 steps of the BC weight
# reaching 0: the question is whether a critic that cannot be exploited holds the skill.
# Everything else is the packaged demonstration recipe (fetch-reach+demos@sbx).
name: fetch-e7-ens
tasks: [fetch-reach-close]
algorithms: [sac]
rewards: [visual-sparse]
demo_ratio: [0.5]
demo_kinds: [expert]
demo_episodes: 7
controls: [constant]
overrides:
  sac:
    bc_decay_steps: 5000
    policy_kwargs: {net_arch: [256, 256], layer_norm: true, n_critics: 5}
seeds: [0, 1, 2]
steps: {fetch-reach-close: 10000}
eval_episodes: 100
curve_every: 1000
curve_episodes: 10
checkpoint_every: 5000
classifiers: [tcnn]
reward_classifiers: [tcnn]
classifier_train: {epochs: 3}
demos_train: 10
demos_test: 10
demos_random: 10
demos_wander: 10
demos_slow: 10
demos_noisy: 40
backend: local
workers: 2
engine: sbx
