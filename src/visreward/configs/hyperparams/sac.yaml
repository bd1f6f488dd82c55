# SAC hyperparameters keyed by visreward task, with a default.
# Sources: rl-baselines3-zoo hyperparams/sac.yml (Pendulum-v1: learning_rate 1e-3;
# MuJoCo envs: learning_starts 10000, defaults otherwise). Budgets are set by the run.
# reacher, fetch-reach: tuned here (see their comments).
default:
  policy: MlpPolicy
  learning_rate: 0.0003
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
pendulum:
  learning_rate: 0.001
  learning_starts: 1000
reacher:
  # Tuned by `visreward tune` (trial 5 of 7 at 50k steps on SBX, seed 0: TPE, median
  # pruner, a narrowed space that keeps the per-step cost: [256, 256], one gradient step
  # per step), then validated at 50k steps on seeds 1, 2, 3 it never used, 100 test
  # episodes each: 92% / 97% / 92% success (mean 94%) against 6% / 6% / 8% for the
  # previous entry (learning_starts 5000, library defaults otherwise: lr 3e-4, gamma 0.99).
  # Same speed as before. fANOVA puts 0.98 of the objective's variance on the learning
  # rate. Rebuild:
  #   visreward tune --task reacher --algo sac --trials 6 --steps 50000 --eval-every 10000
  #     --last-points 2 --engine sbx --startup-trials 3 --no-packaged-first
  #     --space benchmarks/spaces/reacher-sac.yaml --out tunes/reacher-sac
  #   visreward tune --validate tunes/reacher-sac --seeds 1,2,3
  learning_rate: 0.002585598784771463
  learning_starts: 1000
  gamma: 0.9
  reward_scale: 20
pusher:
  learning_starts: 5000
fetch-reach:
  # Tuned by `visreward tune` (trial 5 of 12 at 20k steps on SBX, seed 0; TPE, median
  # pruner), then validated at 20k steps on seeds 1, 2, 3 it never used, 100 test episodes
  # each: 99% / 69% / 78% success (mean 82%) against 63% / 41% / 38% (mean 47%) for the
  # previous entry (learning_starts 1000, gamma 0.95, library defaults otherwise: lr 3e-4,
  # batch 256, tau 0.005, [256, 256], one gradient step per step). It trains at about half
  # the previous entry's steps/s (18-22 against 35-37, two workers busy on 2 cores): a
  # [400, 300] network and two gradient steps every two steps. Rebuild:
  #   visreward tune --task fetch-reach --algo sac --trials 12 --steps 20000
  #     --eval-every 2000 --engine sbx --workers 2 --startup-trials 4 --no-packaged-first
  #     --out tunes/fetch-sac
  #   visreward tune --validate tunes/fetch-sac --seeds 1,2,3 --workers 2
  # Session 24 (issue 34) made its networks [256, 256] and its batch 256 (the tuning's
  # [400, 300] at 512 cost three times the arithmetic per update; the demonstration
  # recipe's networks): at 20k steps, the oracle's dense reward, 100 test episodes, seeds
  # 0-2: 88 / 98 / 99% (mean 95.0%) against 98% for [400, 300] at 512 on seed 0 and the
  # tuning's 99 / 69% on seeds 1, 2 (experiments/speed/fetch-oracle-256.yaml,
  # docs/results/speed.md).
  learning_rate: 0.000322209573397608
  batch_size: 256
  gamma: 0.9
  tau: 0.05
  train_freq: 2
  gradient_steps: 2
  policy_kwargs: {net_arch: [256, 256]}
  reward_scale: 10
# Runs that learn from demonstrations (demo_ratio > 0; visreward.agents.demo_buffer) add
# these entries on top of the task's (agents.algos.hyperparams). Chosen by the A/B runs of
# docs/results/demos-in-learner.md (Fetch, oracle sparse reward, seed 0, 20k steps, half
# of every batch from 40 expert + 10 slow-expert episodes): a LayerNorm critic and a
# behaviour-cloning term of weight 5 on the demonstration rows (SBX only: SB3's SAC has
# neither, so an SB3 run keeps the task's entry). Session 18 added an actor initialised by
# 2000 steps of behaviour cloning that acts from the first step (oracle sparse reward,
# seeds 0-2, 10k steps, 100 test episodes each): 99 / 96 / 100% (mean 98.3%) and 80% on
# the curve at 1k steps, against 94 / 78 / 85% (85.7%) and 2k without it.
# Session 20 (issue 34) made its networks [256, 256] and its batch 256, about a third of
# the gradient update's cost (benchmarks/update_cost.py: 18.9 against 65.5 ms per step on
# one core), by the same A/B on the same seeds: 100 / 100 / 100% (the curve at 80-100% from
# step 0, 100% from 2k) against 99 / 96 / 100% (docs/results/speed.md).
fetch-reach+demos@sbx:
  policy_kwargs: {net_arch: [256, 256], layer_norm: true}
  batch_size: 256
  bc_weight: 5
  bc_pretrain_steps: 2000
  learning_starts: 0
# Reacher's: the same LayerNorm critic on the tuned Reacher entry, an actor initialised by
# 2000 steps of behaviour cloning that acts from the first step, and no BC term. Chosen by
# the Reacher A/B runs of docs/results/demos-in-learner.md (session 18: oracle sparse
# reward, seeds 0-2, 10k steps, half of every batch from 40 expert + 40 noisy-expert
# episodes, 100 test episodes each): 82 / 89 / 86% (mean 85.7%) against 50 / 61 / 77%
# (62.7%) for the previous entry, which had a BC term of weight 5 and no cloned actor.
# The BC term kept pulling the actor onto the noisy demonstrations' actions and its curves
# sagged after their peak; without it they do not. (Fetch's BC term stays: without it
# Fetch stayed at 0%, with or without the cloned actor.)
reacher+demos@sbx:
  policy_kwargs: {net_arch: [256, 256], layer_norm: true}
  bc_pretrain_steps: 2000
  learning_starts: 0
