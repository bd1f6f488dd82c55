# The robot study's Fetch part rebuilt around the controls (issue 32). The regime: the
# learner gets 7 expert demonstrations, the most of the screening's counts at which the
# cloned actor alone (`bc-only`) stays under 50% (3: 1%, 5: 9%, 7: 33%, the paper's 10:
# 88%); the classifier trains on the paper's 10 expert episodes and 10 random, 10 wander,
# 10 slow-expert and 40 noisy-expert ones. The recipe: the packaged `fetch-reach+demos@sbx`
# ([256, 256] LayerNorm networks, batch 256, an actor cloned for 2000 steps,
# learning_starts 0) with its BC term of weight 5 Q-filtered (Nair et al. 2018: a
# demonstration's action is cloned only where the critic rates it above the actor's own),
# and 5000 steps. Chosen on seeds 0-2 (docs/results/controls.md, "Session 23"): visual
# sparse 72 / 94 / 77% (81.0%), while the same recipe rewarded -1 on every step
# (`constant`) gets 1 / 0 / 0%: with no signal the critic rates no demonstration above the
# actor's own action, the filter lets nothing be cloned and the actor leaves the goal.
# Without the filter the BC term clones the 7 episodes for the whole run whatever the
# reward (`constant` 61.7%, visual sparse 69.0% at 5000 steps). At weight 10 the filtered
# visual arm got 84.7% but its `constant` 57 / 0 / 55%: the filter leaks cloning there, so
# weight 5 keeps the control clean. A BC term decaying to 0, 3 gradient steps per step or
# an ensemble of 5 critics each lost the skill once the BC term let go.
#
# Arms, every one with the same demonstrations and recipe: visual-sparse and visual-dense,
# the oracle's sparse and dense rewards, and the three controls: `constant`, `bc-only` (the
# cloned actor, no RL step) and `no-demo-batch` (visual-sparse's recipe without the
# demonstration rows in its batch and without the BC term). Seeds 7-9: the screening used
# 0-2, the v2 studies 4-6. The whole grid runs in about 25 minutes on the 2 cores (demos
# and classifier 2.3 min, 18 runs of 5000 steps, 3 bc-only evaluations).
# The unfiltered BC term's arms (its `constant` is the strongest cloning measured) are a
# separate study, since their recipe differs: --override 'overrides={}'
# --override 'rewards=[visual-sparse]' --override 'controls=[constant]'
# --override control_rewards=null --out studies/robot-fetch-v3-unfiltered
name: robot-fetch-v3
tasks: [fetch-reach-close]
algorithms: [sac]
rewards: [visual-sparse, visual-dense, sparse, dense]
demo_ratio: [0.5]
demo_kinds: [expert]
demo_episodes: 7
controls: [constant, bc-only, no-demo-batch]
overrides: {sac: {bc_qfilter: true}}
control_rewards: [visual-sparse]
seeds: [7, 8, 9]
steps: {fetch-reach-close: 5000}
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
