# The README's main job: from nothing to a finished report in <= 15 minutes on 2 cores.
# Pendulum, SAC, the four paper rewards, one seed; CNN and T-CNN trained and scored, the
# T-CNN's probability is the visual reward. Beyond the paper: 5 random-action episodes join
# the 10 expert demos as negatives. Trained on expert demos alone, the classifiers score
# 1.000 on the test demos yet call the pendulum hanging straight down a success (P = 0.79:
# expert demos never show it at rest, and global average pooling keeps little of where the
# rod is), and SAC learns to hang it down (69% success, reward-health agreement 0.61).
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
demos_random: 5
backend: local
workers: 2
