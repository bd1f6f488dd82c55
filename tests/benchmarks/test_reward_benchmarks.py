"""The experiment scripts (experiments/) and the demonstration benchmark run as the docs
show them (tiny inputs: Pendulum demos, a tiny T-CNN, a TD3 policy of 300 steps), and print
their tables."""

import json
from pathlib import Path

import pytest

from tests.conftest import script_in_process
from visreward.agents import RunSpec
from visreward.agents.train import train_run
from visreward.classifiers import ArchConfig, train_classifier
from visreward.demos.collect import collect
from visreward.demos.dataset import save_dataset
from visreward.tasks import get_task

from ..agents.test_agents import TINY

pytestmark = pytest.mark.e2e  # the second tier of scripts/test.sh

ROOT = Path(__file__).resolve().parents[2]
TINY_ARCH = ArchConfig(kind="tcnn", widths=(4, 8), pathway_widths=(8,), head_width=8)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bench")
    train = collect(get_task("pendulum"), 2, seed=0, random_episodes=1, progress=False)
    test = collect(get_task("pendulum"), 1, seed=1000, progress=False)
    save_dataset(train, folder / "train.h5")
    save_dataset(test, folder / "test.h5")
    clf, _ = train_classifier(train, TINY_ARCH, seed=0, epochs=1, progress_bar=False)
    clf.save(folder / "clf.pt")
    run = folder / "run"
    train_run(RunSpec(task="pendulum", algo="td3", reward="dense", seed=0, steps=300,
                      overrides=TINY["td3"], eval_every=1000, eval_episodes=1,
                      checkpoint_every=1000), run)
    return folder


def _bench(script, *args):
    """Run ``script`` of benchmarks/ or, failing that, of experiments/, in this process
    (the tests are of what it prints): its stdout."""
    path = ROOT / "benchmarks" / script
    path = path if path.exists() else ROOT / "experiments" / script
    code, out, err = script_in_process(path, [str(a) for a in args])
    assert code == 0, err[-2000:]
    return out


def test_reward_grading_prints_each_visual_reward_per_distance_band(inputs):
    out = _bench("reward_grading.py", "--task", "pendulum", "--classifier",
                 inputs / "clf.pt", "--episodes", 2)
    assert "| measure / threshold | frames | P | visual-dense | visual-logit | visual-sparse |" \
        in out
    assert "Spearman(P, -measure)" in out


def test_refine_regularisers_prints_every_variant(inputs):
    out = _bench("refine_regularisers.py", "--task", "pendulum", "--classifier",
                 inputs / "clf.pt", "--train-demos", inputs / "train.h5", "--test-demos",
                 inputs / "test.h5", "--policy", inputs / "run" / "model.zip", "--algo", "td3",
                 "--engine", "sb3", "--episodes", 1, "--rounds", 1)
    for row in ("as trained (no refinement)", "smooth 0.1 + mixup 1", "mixup 1 only",
                "smooth 0.1 only", "neither"):
        assert f"| {row}" in out, row


def test_view_ab_scores_each_arm_on_the_same_states(inputs):
    arm = f"pendulum={inputs / 'clf.pt'}"
    out = _bench("view_ab.py", "--arm", arm, "--arm", arm, "--policy",
                 inputs / "run" / "model.zip", "--algo", "td3", "--engine", "sb3",
                 "--episodes", 1)
    rows = [ln for ln in out.splitlines() if ln.startswith("| pendulum (clf.pt)")]
    # two tables, two arms each; the same classifier on the same states scores the same
    assert len(rows) == 4 and rows[0] == rows[1] and rows[2] == rows[3], out
    assert "called success" in out and "Spearman rho" in out


def test_held_out_grading_prints_each_score(inputs):
    """Pendulum's train demos (expert and random episodes) as the held-out set: a row per
    score, with the random episodes' failures counted apart."""
    out = _bench("held_out_grading.py", "--classifier", inputs / "clf.pt", "--data",
                 inputs / "train.h5")
    for row in ("| P |", "| log-odds of P |", "| progress head |"):
        assert row in out, row
    assert "rho, random + wander failures" in out


def test_demo_throughput_prints_the_pair_ratio(inputs):
    """Both arms train on the same entry, the demonstration arm with the demos given."""
    out = _bench("demo_throughput.py", "--task", "pendulum", "--engine", "sb3", "--steps", 150,
                 "--repeat", 1, "--demos", inputs / "train.h5")
    last = out.strip().splitlines()[-1]
    assert "pendulum sac on sb3, 150 steps, 1 pairs" in last and "ratio " in last, out


def test_pusher_reach_says_the_expert_touches_the_object():
    """One test episode of the scripted expert: its fingertips come within the object's
    radius plus a few cm of its centre, and it removes most of D_P."""
    out = _bench("pusher_reach.py", "--task", "pusher", "--episodes", 1)
    row = next(line for line in out.splitlines() if line.startswith("scripted expert"))
    near, _last, start, _nearest, last = map(float, row.split()[2:])
    assert near < 0.07 and last < 0.2 * start, row


def test_pusher_views_measures_every_camera():
    """Every camera gets a row with five figures for each of the three state sets (the
    expert's states, their last steps, random states)."""
    out = _bench("pusher_views.py", "--episodes", 1, "--states", 2)
    rows = [line for line in out.splitlines()
            if line.startswith(("task camera (pusher-steep)", "d0."))]
    assert len(rows) == 28 and any(r.startswith("d0.55 az270 el-60") for r in rows)
    assert all(r.count(" / ") == 3 * 4 for r in rows), rows


def test_classifier_errors_lists_every_wrong_frame(inputs):
    """A one-epoch tiny classifier on one test episode: the count it prints matches its
    list, each line naming the kind of error, the measure and P."""
    out = _bench("classifier_errors.py", inputs / "clf.pt", inputs / "test.h5").splitlines()
    n = int(out[0].split()[0])
    assert out[0].endswith(")") and "errors in 100 frames" in out[0]
    assert len(out) == 1 + n
    assert all(("false positive" in line or "false negative" in line) and " P " in line
               for line in out[1:])


def test_pusher_critic_scores_the_demonstrations_at_every_curve_point(inputs, tmp_path):
    """Every curve point scored, and a run continued by ``--resume`` keeps the points of
    its first part."""
    args = ["pusher_critic.py", "--task", "pendulum", "--demos", inputs / "train.h5",
            "--every", 100, "--clone-steps", 20, "--critic-steps", 20, "--reward", "sparse",
            "--set", "ent_coef=auto_0.1", "--checkpoint-every", 100, "--out", tmp_path / "r"]
    _bench(*args, "--steps", 100)
    out = _bench(*args, "--steps", 200, "--resume")
    assert json.loads((tmp_path / "r" / "train.json").read_text())["resumed_from"] == 100
    rows = json.loads((tmp_path / "r" / "critic_gap.json").read_text())
    assert [r["step"] for r in rows] == [0, 100, 200]
    assert "| step | success | final D_P [m] | Q(s, a_demo) | Q(s, pi(s)) |" in out
    assert [line.split("|")[1].strip() for line in out.splitlines()
            if line.startswith("| ") and line.split("|")[1].strip().isdigit()] == \
        ["0", "100", "200"]


def test_pusher_critic_runs_a_visual_reward_and_the_bc_only_control(inputs, tmp_path):
    """The harness on a classifier's reward (the demonstrations scored through it), and
    its ``bc-only`` arm: the cloned actor evaluated with no RL step, so no curve point."""
    out = _bench("pusher_critic.py", "--task", "pendulum", "--demos", inputs / "train.h5",
                 "--steps", 100, "--every", 100, "--clone-steps", 20,
                 "--reward", "visual-dense", "--classifier", inputs / "clf.pt",
                 "--set", "policy_kwargs={net_arch: [16]}", "--out", tmp_path / "v")
    assert "visual-dense" in (tmp_path / "v" / "config.json").read_text()
    assert out.count("| 100 |") == 1, out
    out = _bench("pusher_critic.py", "--task", "pendulum", "--demos", inputs / "train.h5",
                 "--steps", 0, "--clone-steps", 20, "--reward", "constant",
                 "--control", "bc-only", "--set", "policy_kwargs={net_arch: [16]}",
                 "--out", tmp_path / "b")
    assert (tmp_path / "b" / "model.zip").exists()
    assert '"control": "bc-only"' in (tmp_path / "b" / "config.json").read_text()


def test_report_stats_prints_scipys_and_the_reports_p_side_by_side():
    out = _bench("report_stats.py", "--n", 3, 7, "--repeat", 1)
    assert "| n | p (scipy) | p (report) | scipy [s] | report [s] | ratio |" in out
    assert "the p-values equal to the last bit" in out


def test_start_outcomes_and_handover_read_a_run_with_demonstration_starts(tmp_path):
    """A tiny Pusher run whose every training episode starts from the one expert
    demonstration (``demo_start_share`` 1): start_outcomes finds no episode of the task's
    own start and counts each finished episode once; start_handover scores its policy from
    each step asked."""
    ds = collect(get_task("pusher"), 1, seed=1, progress=False)
    demos = save_dataset(ds, tmp_path / "pusher.h5")
    run = tmp_path / "run"
    _bench("pusher_critic.py", "--demos", demos, "--steps", 300, "--every", 300,
           "--clone-steps", 0, "--no-qfilter", "--set", "bc_weight=0",
           "--set", "demo_start_share=1", "--set", "policy_kwargs={net_arch: [16]}",
           "--set", "batch_size=16", "--out", run)
    out = _bench("start_outcomes.py", run, "--parts", 1)
    rows = [line.split("|") for line in out.splitlines() if line.startswith("| 1/1 |")]
    assert rows and all(r[2].strip() != "0-0" for r in rows), out
    assert sum(int(r[3]) for r in rows) >= 3, out
    out = _bench("start_handover.py", run, "--demos", demos, "--steps", 0, 5,
                 "--episodes", 1)
    rows = [line.split("|")[1].strip() for line in out.splitlines() if line.startswith("| ")]
    assert "1 demonstrations" in out and rows[1:] == ["0", "5"], out
