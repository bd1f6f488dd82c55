# The robot study's Fetch part through the view and data its classifier needs (issue 25):
# robot-fetch's recipe (SAC on SBX with the tuned Fetch entry; half of every batch from
# the training demonstrations' 40 expert and 10 slow-expert episodes; the packaged
# `fetch-reach+demos@sbx` entry: LayerNorm critic, BC weight 5), seen through
# `fetch-reach-close`, with 40 noisy-expert episodes added to the classifier's data.
#
# View: fetch-reach-close, fetch-reach-goal's side and front views (following the goal)
# from 0.2 m instead of 0.4 m. Through fetch-reach-goal (configs/studies/robot-fetch.yaml)
# the visual reward taught Fetch (83.0%), but its classifier agreed with the oracle on only
# 91-94% of the visited states: the policies hover at the 1 cm threshold. The closer view
# alone moved the errors to false failures at 0.5-1 cm (agreement 0.929), since the
# expert's success frames sit within millimetres of the goal; noisy-expert episodes
# (the expert with action noise 0.5) fill the whole 1 cm ball with success frames and its
# edge with failures, and a seed-0 probe agreed on 0.985 (docs/results/robot/fetch-close).
# Rewards: visual-sparse with and without demonstrations in the learner. Cut: the dense
# oracle (its runs do not render, so they are robot-fetch's runs again: 30.0% at 10k, as
# robot-reacher-close's dense runs repeated robot-reacher's exactly), the oracle's sparse
# reward, visual-dense and TD3 (robot-fetch's header).
#
# Seeds 1-3 (the tuning and the probe used seed 0); budget 10k steps, as robot-fetch.
name: robot-fetch-close
tasks: [fetch-reach-close]
algorithms: [sac]
rewards: [visual-sparse]
demo_ratio: [0.5, 0]
seeds: [1, 2, 3]
steps: {fetch-reach-close: 10000}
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
demos_noisy: 40
backend: local
workers: 2
engine: sbx
