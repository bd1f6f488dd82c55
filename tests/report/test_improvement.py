"""The report's probability of improvement (rliable) where the runs do not fill a matrix:
the cell or a note says why a figure is missing, and an unexpected error is not hidden."""

import json

import numpy as np
import pandas as pd
import pytest

import visreward.report as report
from visreward.report import write_report
from visreward.report.stats import improvement, rliable_estimates
from visreward.rewards import get_reward

MISSING = "– (runs missing for a full matrix)"


def _result(root, task, reward, seed, success, ratio=0.0):
    """One run's result.json as a study writes it (SAC)."""
    slug = f"{reward}+demos{ratio:g}" if ratio else reward
    d = root / "runs" / task / "sac" / slug / f"seed{seed}"
    d.mkdir(parents=True)
    visual = get_reward(reward).visual
    (d / "result.json").write_text(json.dumps({
        "spec": {"task": task, "algo": "sac", "reward": reward, "seed": seed, "steps": 1000,
                 "demo_ratio": ratio, "classifier": f"x/{task}-tcnn.pt" if visual else None},
        "train": {"steps": 1000, "wall_s": 60.0, "steps_per_s": 10.0,
                  "health": {"agreement": 0.9, "exploitation_suspected": False}
                  if visual else {}},
        "eval": {"success_rate": success, "mean_episode_length": 50,
                 "test_ms_per_step": 1.0}}))


def _frame(rows):
    return pd.DataFrame([dict(zip(("task", "algo", "reward", "reward_arch", "seed",
                                   "demo_ratio", "success_rate"), r, strict=True))
                         for r in rows])


def test_neither_rliable_nor_the_code_raise_for_a_matrix_that_is_not_full():
    """What the report relies on: a comparison without a full (runs x tasks) matrix gives
    ``None`` (improvement) or leaves the reward out (rliable_estimates), it raises nothing."""
    keys = ["algo", "reward", "reward_arch", "seed"]
    full = _frame([(t, "sac", "sparse", "", s, r, 0.1 + r + 0.01 * s)
                   for t in ("a", "b") for r in (0.0, 0.5) for s in (0, 1)])
    assert improvement(full, "demo_ratio", 0.5, 0.0, keys, reps=20)["point"] == 1.0
    only_a = full[(full.demo_ratio == 0.5) & (full.task == "a")]
    only_b = full[(full.demo_ratio == 0.0) & (full.task == "b")]
    assert improvement(pd.concat([only_a, only_b]), "demo_ratio", 0.5, 0.0, keys) is None
    assert improvement(full[full.demo_ratio == 0.5], "demo_ratio", 0.5, 0.0, keys) is None
    assert improvement(full.iloc[:0], "demo_ratio", 0.5, 0.0, keys) is None
    ragged = _frame([(t, "sac", r, "", s, 0.0, 0.5) for t in ("a", "b")
                     for r, seeds in (("dense", (0, 1)), ("sparse", (0,))) for s in seeds]
                    + [("a", "sac", "visual-dense", "tcnn", 0, 0.0, 0.5)])
    est = rliable_estimates(ragged, reps=20)
    assert {k: (v["runs"], v["tasks"]) for k, v in est["iqm"].items()} == {
        "dense": (2, 2), "sparse": (1, 2)}  # visual-dense has no run on task b
    assert est["probability_of_improvement"] == {}  # 2 runs against 1
    assert rliable_estimates(ragged.iloc[:0]) == {}


def test_a_paired_comparison_without_a_full_matrix_says_why_its_figure_is_missing(tmp_path):
    """Demonstration runs (ratio 0.5) on pendulum only and the ratio-0 runs on reacher only:
    no pair, so no probability of improvement, and the cell says so."""
    for s in (0, 1):
        _result(tmp_path, "pendulum", "sparse", s, 0.8, ratio=0.5)
        _result(tmp_path, "reacher", "sparse", s, 0.2)
    section = write_report(tmp_path).read_text().split("## Demonstrations in the learner")[1]
    row = next(line for line in section.splitlines() if line.startswith("| sparse | 0.5 |"))
    cells = [c.strip() for c in row.split("|")[1:-1]]
    assert cells[2] == "0" and cells[6] == MISSING and cells[7] == "–"


def test_the_statistics_name_the_probabilities_of_improvement_they_cannot_give(tmp_path):
    """dense has 2 runs with a result on both tasks, sparse 1: rliable's IQM of each is
    given, P(dense > sparse) is not, and a note says why."""
    for t in ("pendulum", "reacher"):
        for s in (0, 1):
            _result(tmp_path, t, "dense", s, 0.9 - 0.1 * s)
        _result(tmp_path, t, "sparse", 0, 0.3)
    stats = write_report(tmp_path).read_text().split("## Statistics")[1].split("\n## ")[0]
    assert "| dense | 0.850 |" in stats and "| 2 x 2 |" in stats and "| 1 x 2 |" in stats
    assert (f"P(dense > sparse): {MISSING}: runs x tasks with a result on every task, "
            f"dense 2 x 2, sparse 1 x 2") in stats
    assert "P(visual" not in stats  # no visual runs: no note on their comparisons


def test_no_reward_with_a_full_matrix_is_said(tmp_path):
    _result(tmp_path, "pendulum", "dense", 0, 0.9)
    _result(tmp_path, "reacher", "sparse", 0, 0.3)
    _result(tmp_path, "reacher", "dense", 0, 0.9)
    stats = write_report(tmp_path).read_text().split("## Statistics")[1].split("\n## ")[0]
    assert f"P(dense > sparse): {MISSING}: runs x tasks with a result on every task, " \
           f"dense 1 x 2, sparse none" in stats


@pytest.mark.parametrize("name", ["improvement", "rliable_estimates"])
def test_an_unexpected_error_in_the_estimates_is_not_hidden(tmp_path, monkeypatch, name):
    """Only a missing matrix is expected (and raises nothing): an error is a bug to see,
    not a dash in a cell."""
    for s in (0, 1):
        _result(tmp_path, "pendulum", "sparse", s, 0.8, ratio=0.5)
        _result(tmp_path, "pendulum", "sparse", s, 0.2)

    def broken(*args, **kwargs):
        raise RuntimeError("a bug in the estimate")

    monkeypatch.setattr(report, name, broken)
    with pytest.raises(RuntimeError, match="a bug in the estimate"):
        write_report(tmp_path)


def test_iqm_and_improvement_equal_rliables_own_bit_for_bit():
    """The report's IQM and probability of improvement (visreward.report.stats) are
    rliable's, computed without scipy's per-call overhead: the same floats, ties included."""
    from rliable import metrics

    from visreward.report.stats import iqm, probability_of_improvement

    rng = np.random.default_rng(0)
    for i in range(300):
        n, m, tasks = (int(v) for v in rng.integers(1, 9, 3))
        if i % 2:  # success rates on a coarse grid: many ties, some equal columns
            x, y = rng.integers(0, 4, (n, tasks)) / 3, rng.integers(0, 4, (m, tasks)) / 3
        else:
            x, y = rng.random((n, tasks)), rng.random((m, tasks))
        assert probability_of_improvement(x, y) == metrics.probability_of_improvement(x, y)
        assert probability_of_improvement(x, x) == metrics.probability_of_improvement(x, x)
        assert iqm(x)[0] == metrics.aggregate_iqm(x)
