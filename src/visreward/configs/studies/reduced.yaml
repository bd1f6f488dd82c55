# The paper's grid shape (4 tasks x 4 algorithms x 4 rewards) with 2 seeds at budgets that
# fit <= 8 hours on a 2-core machine with 2 workers. Cost model, measured on this study's own
# finished runs (1 torch thread per worker, 2 workers busy): DDPG ~90 steps/s on Pendulum,
# ~65 on Reacher; TD3 and SAC ~60 (twin critics), visual runs ~50 (classifier and render per
# step); PPO ~600-2000 steps/s; plus ~1 min of evaluation (100 test episodes) per run. A
# 40k-step MuJoCo task then costs about 2.5 h of the two workers (24 off-policy runs), so
# 20k + 40k + 45k + 40k (the first cut) came to about 9.5 h. Pendulum (20k) and Reacher
# (40k) had finished runs and keep their budgets; Pusher and Fetch, not yet started, were cut
# to 25k and 30k (~7.9 h in all, classifier stage ~0.3 h included). Fetch was then cut to
# 20k, again before any Fetch run started: `study status`'s cost model (median steps/s of
# the 76 finished runs) put the 52 runs left at ~2.9 h, more than the working session had
# left. At 20k the grid costs ~7 h of an idle machine (the finished runs at their class's
# median speed: 4 Pendulum runs trained 5-10x slower beside CI and count ~1.5 h more in
# their stored wall times). Why these: SAC's
# Pendulum curve reaches 100% oracle success from 5k dense steps, so 20k leave room for the
# harder rewards; Reacher at 40k shows the MuJoCo tasks starting to learn (TD3 dense 15-27%
# success); Pusher gets the smallest budget because at its 1 cm threshold even the scripted
# expert succeeds in only 47% of episodes (issue 2), so no agent here will; Fetch, which an
# agent can learn in few steps (the expert is on the goal after ~4 steps), gets as many as
# Pendulum, whose off-policy agents learned it within 5-10k steps. All stay
# far short of the paper's 10M, so expect low MuJoCo success. 5 random-action and 10
# noisy-expert episodes join the expert demos (see the README: classifiers trained on expert
# demos alone are fooled or degenerate).
# Since then SAC's Fetch entry is tuned (configs/hyperparams/sac.yaml: dense 82% mean success
# at 20k steps on seeds 1-3, against 47% for the entry this study first ran with); its
# Fetch SAC runs hash differently, so a resumed study trains them again rather than mixing.
# So is SAC's Reacher entry (dense 92% / 97% / 92% at 50k steps on seeds 1-3, against 6% /
# 6% / 8% for the entry this study ran with; its curves are at 100% of 10 episodes from 40k,
# this study's Reacher budget), and its Reacher SAC runs hash differently too. TD3's
# Fetch and Reacher entries and PPO's Pendulum entry were tuned and kept (no clear win on
# seeds 1-3; README, "Tuning the oracle baselines"): packaged TD3 dense reaches a mean 48%
# on Fetch at 20k and 18% on Reacher at 50k, packaged PPO 2% on Pendulum at 20k (this
# study's budget) and 80% at 30k. Pusher's dense reward (-D_P) is flat until the arm
# touches the object, and SAC at 30k never moved it (0%, against the expert's 47%). DDPG
# is not tuned. The budgets here are unchanged.
# Pusher here is the registered task `pusher` (Gymnasium's Pusher-v5 through the paper's
# camera, the paper's 1 cm threshold), not a variant: docs/results/tasks.md measured that
# physics lets a push reach the goal within 100 steps from every start the task draws, and
# the corner-push expert (task revision 2) now succeeds in 95% / 92% of training / test
# seeds (the 47% above was the earlier bar-pushing expert's). The view chosen for Pusher's
# classifier, `pusher-close`, is a camera beside it that this grid does not use, to keep
# the paper's view.
name: reduced
tasks: [pendulum, reacher, pusher, fetch-reach]
algorithms: [ddpg, td3, sac, ppo]
rewards: [dense, sparse, visual-dense, visual-sparse]
seeds: [0, 1]
steps: {pendulum: 20000, reacher: 40000, pusher: 25000, fetch-reach: 20000}
eval_episodes: 100
curve_every: 5000
curve_episodes: 5
checkpoint_every: 10000
classifiers: [cnn, tcnn, fast]
reward_classifiers: [tcnn]
demos_train: 10
demos_test: 10
demos_random: 5
demos_noisy: 10
backend: local
workers: 2
# Engine: SB3, as its 128 finished runs (the README's figures) were trained; naming sbx here
# would make every one stale (kept aside under superseded/ and rerun). Re-costed for SBX
# with benchmarks/engines.py's measured ratios (SBX / SB3 steps/s: DDPG 1.2-2.1, TD3
# 1.2-1.8, SAC 1.7-2.2; PPO, a small share of the grid, about even after compilation): the
# off-policy runs, ~90% of the ~7 h, would take ~4.5 h, so on `engine: sbx` the same 8 hours
# buy budgets ~1.5x these (e.g. Reacher 60k, Fetch 30k, the Fetch cut undone).
engine: sb3
