# The robot study's Reacher part rebuilt around the controls (issue 32). The regime: the
# learner gets imperfect demonstrations only, the 40 noisy-expert episodes of the training
# demonstrations (the expert with Gaussian action noise), no perfect expert; the classifier
# trains on the paper's 10 expert episodes and those 40, 10 random and 10 wander ones. Chosen
# by the regime screening on seeds 0-2 (docs/results/controls.md): there the cloned actor
# alone (`bc-only`) and the same recipe with a reward of -1 on every step (`constant`) stay
# far below the visual reward, while with the paper's 10 experts in the learner nothing
# learns in 10k steps. Budget 15k steps: at 10k the screening's visual-sparse runs gave 77%
# and 76% on the test episodes (seeds 0 and 1), their curves reaching 100% only at the last
# points, still closing in (2.4 mm at 10k).
#
# Arms, every one with the same demonstrations and the packaged `reacher+demos@sbx` recipe
# (LayerNorm critic, an actor cloned for 2000 steps, learning_starts 0, no BC term):
# visual-sparse and visual-dense, the oracle's sparse and dense rewards, and the three
# controls: `constant`, `bc-only` and `no-demo-batch` (visual-sparse's recipe without the
# demonstration rows in its batch). Seeds 7-9: the screening used 0-2, the v2 studies 4-6.
# Run in parts of at most about 2 hours of the 2 cores, each a subset of this grid
# (finished runs are kept by the next part):
#   part 1: --override 'rewards=[visual-sparse]' --override 'controls=[constant, bc-only]'
#           --override control_rewards=null
#   part 2: the rest (this file as it is)
name: robot-reacher-v3
tasks: [reacher-close]
algorithms: [sac]
rewards: [visual-sparse, visual-dense, sparse, dense]
demo_ratio: [0.5]
demo_kinds: [noisy-expert]
controls: [constant, bc-only, no-demo-batch]
control_rewards: [visual-sparse]
seeds: [7, 8, 9]
steps: {reacher-close: 15000}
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
demos_noisy: 40
backend: local
workers: 2
engine: sbx
