# The README's main job: from nothing to a finished report in <= 15 minutes on 2 cores.
# Pendulum, SAC, the four paper rewards, one seed; CNN and T-CNN trained and scored on the
# paper's data (10 expert demos for training, 10 for testing), the T-CNN's probability is the
# visual reward. Both classifiers read two coordinate channels besides RGB: without them,
# trained on expert demos alone, they scored 1.000 on the test demos yet called the pendulum
# hanging straight down a success (P = 0.62 to 0.96: a vertical rod looks the same up or
# down once globally pooled), and SAC learned to hang it down (69% success).
name: quick
tasks: [pendulum]
algorithms: [sac]
rewards: [dense, sparse, visual-dense, visual-sparse]
seeds: [0]
steps: {pendulum: 15000}
eval_episodes: 100
curve_every: 2500
curve_episodes: 5
checkpoint_every: 5000
classifiers: [cnn, tcnn]
reward_classifiers: [tcnn]
demos_train: 10
demos_test: 10
demos_random: 0
backend: local
workers: 2
# SAC trains on SBX (JAX): benchmarks/engines.py measured it 1.7-1.8x faster than SB3 here
# (Pendulum SAC 3000 steps, end to end with its ~6-12 s of JAX compilation: 1.84 dense,
# 1.71 visual-dense), at equal success (Pendulum SAC 15k steps, 100 test episodes: 100% on
# both engines).
engine: sbx
# SAC's networks [64, 64] instead of the library's [256, 256] (issue 34): Pendulum's 3-number
# observation needs no more, and the update, most of a Pendulum run's step, costs about a
# tenth. Chosen on seeds 0-2 (2026-12-23, docs/results/quick-study.md): 100% success with all
# four rewards on every seed, as before; each oracle run about 1 min instead of 2.8.
overrides:
  sac: {policy_kwargs: {net_arch: [64, 64]}}
