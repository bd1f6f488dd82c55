# The robot study's Fetch part (issue 25): does a visual reward teach Fetch Reach once the
# demonstrations are in the learner as well as in the classifier? SAC on SBX with the
# tuned Fetch entry; each reward trained without demonstrations in the learner (demo_ratio
# 0, the paper's setting) and with half of every batch drawn from the training
# demonstrations' transitions (its 40 expert and 10 slow-expert episodes), using the packaged
# `fetch-reach+demos@sbx` entry of configs/hyperparams/sac.yaml (LayerNorm critic and a
# behaviour-cloning term on the demonstration rows, chosen by the A/B runs in
# docs/results/demos-in-learner.md).
#
# View: fetch-reach-goal (side and front views following the goal): its success head was
# never exploited in session 13's runs (agreement 0.997 to 1.000), while the paper's side
# view was. Rewards: dense is the oracle's reference (at demo ratio 0 only,
# `demo_rewards`); visual-sparse is the classifier's binary reward (P >= 0.5). Cut for time, named here so nobody looks for them: the
# oracle's sparse reward and visual-dense (2P - 1 is as sharp as visual-sparse through
# this view's P), and TD3 (its oracle stays under 80% on Fetch, configs/studies/robot.yaml).
#
# Seeds 1-3: the Fetch tuning used seed 0. Budget 10k steps (the acceptance's limit is
# 20k): the A/B run of this recipe reached 100% of its curve's 10 episodes at 2.5k. Cost, measured on the 2 cores with
# 2 workers: see docs/results/robot/fetch/README.md.
name: robot-fetch
tasks: [fetch-reach-goal]
algorithms: [sac]
rewards: [visual-sparse, dense]
demo_ratio: [0.5, 0]
demo_rewards: [visual-sparse]
seeds: [1, 2, 3]
steps: {fetch-reach-goal: 10000}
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
demos_slow: 10
backend: local
workers: 2
engine: sbx
