# A study of a task that visreward does not ship: examples/my_tasks.py registers
# `mountain-car`, and `plugins:` imports it here and in every worker, so the task names
# below validate. Run from the repository root:
#   PYTHONPATH=examples .venv/bin/visreward study run examples/my_study.yaml
# (or name the file: plugins: [examples/my_tasks.py], a path taken from the current folder).
name: my-study
plugins: [my_tasks]
tasks: [mountain-car]
algorithms: [sac]
rewards: [dense, visual-dense]
seeds: [0]
steps: {mountain-car: 5000}
eval_episodes: 20
curve_every: 1000
curve_episodes: 3
checkpoint_every: 2500
classifiers: [fast]
reward_classifiers: [fast]
demos_train: 5
demos_test: 5
demos_random: 5
workers: 2
