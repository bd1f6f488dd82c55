# Superseded for the demonstration work by `robot-fetch` (issue 25: visual-sparse with
# demonstrations in the learner, 83% on Fetch at 10k; docs/results/robot/fetch/); this
# preset is the refinement study of issue 15, kept as it was.
# Refinement on the robot tasks (visreward.refine, issue 15): does a classifier that keeps
# learning from the agent's frames stop the exploitation that makes fixed visual rewards
# fail on Reacher and Fetch? Each visual-dense run is trained three times: with the paper's
# fixed classifier (off), with VICE (policy frames as negatives, no oracle) and with query
# (up to 100 frames labelled by the oracle per run); dense is the oracle's reference.
#
# NOT YET RUN to completion. Budgets: Fetch 30k, Reacher 50k. SAC's entries for both are
# tuned (`visreward tune`, see configs/hyperparams/sac.yaml), and their dense reward, over
# seeds 1-3 the tunings never used and 100 test episodes each, reaches: Fetch 99% / 69% /
# 78% (mean 82%) at 20k steps, against 47% for the previous entry; Reacher 92% / 97% / 92%
# (mean 94%) at 50k, against 6% / 6% / 8% for the previous entry (its learning curves
# at 40k: 100% of 10 episodes on each seed). 30k on Fetch leaves room for the visual rewards.
# TD3's entries were tuned too and kept (README, "Measured: TD3 on ..."): the packaged
# TD3 dense reaches 11% / 82% / 50% (mean 48%) on Fetch at 20k and 20% / 34% / 0% (mean
# 18%) on Reacher at 50k over seeds 1-3, and the tuned entries' 52% and 26% were not
# clear wins. On a third of its seeds TD3's actor saturates (one corner action on every
# step), so expect TD3's oracle to stay under 80% on both tasks. Cost: 48 runs; about
# 2.5 h for Fetch (the tuned SAC entry trains at ~20 steps/s per worker with 2 workers
# busy, TD3 at ~50) and about 3.5 h for Reacher (SAC ~45 steps/s per worker with 2 busy,
# visual runs slower), plus ~1 min of evaluation per run. Reacher was 100k before its
# entry was tuned.
#
# Before running it, read the README's "Views that follow the goal" (session 13): through
# fetch-reach-goal no success head was exploited (agreement 0.997 to 1.000), but no visual
# run succeeded at 20k either: that view's P is too sharp to learn from, and its graded
# progress head (progress_target: completion, with demos_slow) was exploited on unseen
# frames. This preset still runs the paper's views. Session 14 refined that progress head
# (`visual-progress` with vice or query, README "Refining the progress head"): both stopped
# the exploit and flattened the head where the policy went; 0% at 20k again.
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
steps: {fetch-reach: 30000, reacher: 50000}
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
