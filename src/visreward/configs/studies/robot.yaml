# Refinement on the robot tasks (visreward.refine, issue 15): does a classifier that keeps
# learning from the agent's frames stop the exploitation that makes fixed visual rewards
# fail on Reacher and Fetch? Each visual-dense run is trained three times: with the paper's
# fixed classifier (off), with VICE (policy frames as negatives, no oracle) and with query
# (up to 100 frames labelled by the oracle per run); dense is the oracle's reference.
#
# NOT YET RUN to completion. Budgets: Fetch 30k. SAC's Fetch entry is tuned (`visreward
# tune`, see configs/hyperparams/sac.yaml): its dense reward reached 99% / 69% / 78% success
# (mean 82%) at 20k steps on seeds 1-3, 100 test episodes each, against 47% for the previous
# entry; 30k leaves room for the visual rewards and for TD3, whose entry is not tuned yet.
# Reacher 100k is not the tuned oracle's budget (Reacher is not tuned: one trial at 200k
# steps costs ~1.5 h here): TD3 dense at the packaged entry is at 0% to 130k, 10% at 140k;
# SAC 20% at 100k, measured here, so expect the oracle itself to fail Reacher at this
# budget. Cost: 48 runs; about 2.5 h for Fetch (the tuned SAC entry trains at ~20 steps/s
# per worker with 2 workers busy, TD3 at ~50) and 6.5 h for Reacher, plus ~1 min of
# evaluation per run.
#
# The Fetch classifier is trained on 10 expert and 10 random episodes, without noisy-expert
# negatives: those end 1 to 3 cm from the goal, 2 to 6 px from its successes, and a T-CNN
# trained on them recalls 0.37 of the test successes (0.64 without them, precision 0.998).
name: robot
tasks: [fetch-reach, reacher]
algorithms: [td3, sac]
rewards: [dense, visual-dense]
refine: ["off", vice, query]
refine_every: 2500
queries: 100
seeds: [0, 1, 2]
steps: {fetch-reach: 30000, reacher: 100000}
eval_episodes: 100
curve_every: 5000
curve_episodes: 10
checkpoint_every: 10000
classifiers: [tcnn]
reward_classifiers: [tcnn]
demos_train: 10
demos_test: 10
demos_random: 10
demos_noisy: 0
backend: local
workers: 2
engine: sbx
