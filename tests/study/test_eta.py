import pytest

from visreward.agents.callbacks import format_left
from visreward.agents.spec import RunSpec
from visreward.study.eta import CostModel, time_left
from visreward.study.runner import Progress


def result(task, algo, reward, steps_per_s, test_ms=2.0):
    return {
        "spec": {"task": task, "algo": algo, "reward": reward, "seed": 0, "steps": 1000},
        "train": {"steps": 1000, "steps_per_s": steps_per_s},
        "eval": {"test_ms_per_step": test_ms},
    }


def spec(task, algo, reward, steps=6000, seed=0):
    clf = f"classifiers/{task}-tcnn.pt" if reward.startswith("visual") else None
    return RunSpec(task=task, algo=algo, reward=reward, seed=seed, steps=steps, classifier=clf)


def test_cost_is_steps_over_the_median_speed_of_the_most_similar_runs():
    model = CostModel(
        eval_episodes=10,
        results=[
            result("reacher", "sac", "dense", 60.0),
            result("reacher", "sac", "dense", 5.0),  # shared the machine: the median ignores it
            result("reacher", "sac", "sparse", 40.0),
            result("reacher", "sac", "visual-dense", 30.0, test_ms=3.0),
            result("pendulum", "ppo", "dense", 2000.0, test_ms=0.5),
        ],
    )
    test_s = 10 * 100 * 2.0 / 1e3  # 10 episodes of 100 steps at the median 2 ms
    assert model.seconds(spec("reacher", "sac", "dense")) == pytest.approx(6000 / 40 + test_s)
    # another task: the same algorithm and reward kind elsewhere
    assert model.seconds(spec("pusher", "sac", "visual-sparse")) == pytest.approx(
        6000 / 30 + 10 * 100 * 3.0 / 1e3
    )
    # an algorithm never seen: any run
    assert model.seconds(spec("pusher", "td3", "dense")) is not None
    assert CostModel(10).seconds(spec("pusher", "td3", "dense")) is None


def test_time_left_sums_remaining_costs_over_workers():
    model = CostModel(eval_episodes=0, results=[result("reacher", "sac", "dense", 10.0)])
    queued = [spec("reacher", "sac", "dense", seed=s) for s in range(3)]
    running = [(spec("reacher", "sac", "dense", seed=9), 500.0)]
    assert time_left(model, queued, running, workers=2) == pytest.approx((3 * 600 + 100) / 2)
    assert time_left(CostModel(0), queued) is None
    assert format_left(None) == "?" and format_left(90) == "1.5 min"


def test_progress_line_counts_and_costs_the_runs_left():
    model = CostModel(eval_episodes=0, results=[result("reacher", "sac", "dense", 10.0)])
    todo = [spec("reacher", "sac", "dense", seed=s) for s in range(4)]
    prog = Progress(total=6, done=2, workers=2, model=model, todo=todo)
    assert prog.line() == "runs: 2 done, 0 running, 0 failed, 4 queued; about 20 min left"
    prog.start(todo[0])
    prog.start(todo[1])
    assert "2 running, 0 failed, 2 queued" in prog.line()
    prog.finish(todo[0], result("reacher", "sac", "dense", 10.0))
    prog.finish(todo[1], None)
    line = prog.line()
    assert line.startswith("runs: 3 done, 0 running, 1 failed, 2 queued; about 10 min left")
