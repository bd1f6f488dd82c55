# The robot study's Reacher part (issue 25): does a visual reward teach Reacher once the
# demonstrations are in the learner as well as in the classifier? SAC on SBX with the
# tuned Reacher entry; each reward trained without demonstrations in the learner
# (demo_ratio 0, the paper's setting) and with half of every batch drawn from the training
# demonstrations' transitions: its 40 expert and 40 noisy-expert episodes (`demo_kinds`).
# Reacher's slow-expert episodes scale a computed-torque law down to a weak controller, so
# they are left out; noisy-expert episodes show the approach from many nearby states
# (behaviour cloning alone on 200 expert + 50 noisy-expert episodes: 35% success, against
# 0% on 40 experts alone and 15% on 200; docs/results/demos-in-learner.md. The 40 + 40 mix
# of this study was not cloned alone when it was chosen; cloned alone later with the
# packaged cloning of session 18 (2000 steps, the bc-only control, the same episodes'
# states and actions through reacher-close), it gives 21.7% on seeds 4-6:
# docs/results/controls.md). The packaged `reacher+demos@sbx` entry of
# configs/hyperparams/sac.yaml adds a LayerNorm critic and a behaviour-cloning term.
#
# View: reacher (the paper's top-down view): through it the classifier called 0.2% of the
# failure frames 4 cm or more from the target successes, against 2.0% through the
# goal-following reacher-goal view (README, "reacher-goal, measured once").
# Rewards: dense is the oracle's reference (at demo ratio 0 only, `demo_rewards`); sparse
# is the oracle's binary reward, the control that shares the learner's demonstrations and
# recipe with the visual one; visual-sparse is the classifier's (P >= 0.5). Cut for time:
# visual-dense (2P - 1 is about as sharp as visual-sparse through a sharp P) and TD3 (its
# oracle did not reach 80% on Reacher in configs/studies/robot.yaml's budget).
#
# Seeds 1-3: the Reacher tuning used seed 0. Budget 10k steps: the A/B run of this recipe
# reached 100% of its curve's 10 episodes at 5k. Cost, measured on the 2 cores with 2
# workers: see docs/results/robot/reacher/README.md (42 min with tests beside it).
name: robot-reacher
tasks: [reacher]
algorithms: [sac]
rewards: [visual-sparse, sparse, dense]
demo_ratio: [0.5, 0]
demo_rewards: [visual-sparse, sparse]
demo_kinds: [expert, noisy-expert]
seeds: [1, 2, 3]
steps: {reacher: 10000}
eval_episodes: 100
curve_every: 1000
curve_episodes: 10
checkpoint_every: 5000
classifiers: [tcnn]
reward_classifiers: [tcnn]
classifier_train: {epochs: 3}
demos_train: 40
demos_test: 10
demos_random: 10
demos_wander: 10
demos_noisy: 40
backend: local
workers: 2
engine: sbx
