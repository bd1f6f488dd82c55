"""The speed benchmarks run (in-process, tiny budgets) and print what they promise."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(importlib.util.find_spec("sbx") is None,
                                reason="the sbx engine is installed by scripts/setup.sh")


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def test_profile_run_files_every_sample_under_a_part(capsys, tmp_path):
    bench = _load("profile_run")
    assert bench.classify({"LearningCurve.record", "DummyVecEnv.step_wait"}) == "curve episodes"
    assert bench.classify({"SAC.train", "ReplayBuffer.sample"}) == "replay sampling"
    assert bench.classify({"main"}) == "other"
    out = tmp_path / "p.json"
    assert bench.main(["--task", "pendulum", "--reward", "dense", "--steps", "300",
                       "--eval-every", "150", "--eval-episodes", "1", "--json", str(out),
                       "learning_starts=100", "batch_size=32",
                       "policy_kwargs={net_arch: [16]}"]) == 0
    text = capsys.readouterr().out
    assert "| gradient update |" in text and "| curve episodes |" in text
    import json

    res = json.loads(out.read_text())
    assert res["steps"] == 300 and res["ms_per_step"] == pytest.approx(
        sum(res["parts"].values()), abs=0.01)


def test_cli_startup_times_both_sides_and_prints_the_ratio(capsys):
    """Against this checkout's own HEAD (exported with git archive), one run per side."""
    assert _load("cli_startup").main(["--base", "HEAD", "--runs", "1"]) == 0
    out = capsys.readouterr().out
    assert "visreward --help, median of 1" in out and "this checkout" in out and "x" in out


def test_update_cost_times_the_variants_side_by_side(capsys):
    """The plain update, the whole recipe (which builds every lever of the others) and the
    recipe with REDQ's critic."""
    bench = _load("update_cost")
    assert bench.main(["--task", "pendulum", "--fill", "300", "--calls", "2", "--repeat", "1",
                       "--only", "plain,recipe (all three),"
                       "that + REDQ 4 critics (target: min of 2)"]) == 0
    text = capsys.readouterr().out
    assert "| plain |" in text and "| recipe (all three) |" in text and "| 1.00 |" in text
    assert "| that + REDQ 4 critics (target: min of 2) |" in text


def test_fetch_step_times_both_lookups_and_finds_the_same_observations(capsys):
    assert _load("fetch_step").main(["--steps", "40", "--rounds", "2"]) == 0
    out = capsys.readouterr().out
    assert "| indexed |" in out and "| by name |" in out
    assert "the same observations: True" in out


def test_versus_commit_trains_both_sides_and_prints_the_ratio(capsys):
    """The base side is the committed tree exported from git (HEAD here), the other this
    checkout; both train for real and the ratio of their steps/s is printed."""
    bench = _load("versus_commit")
    assert bench.main(["--base", "HEAD", "--recipe", "pendulum-oracle", "--steps", "200",
                       "--eval-every", "200", "--runs", "1", "learning_starts=100",
                       "policy_kwargs={net_arch: [16]}"]) == 0
    out = capsys.readouterr().out
    assert "| HEAD |" in out and "| this checkout |" in out
    assert "ratio (this checkout / HEAD): " in out
    with pytest.raises(SystemExit):
        bench.main(["--recipe", "fetch-demos"])  # no --demos: refused before any run


def test_device_profile_prints_the_classifier_stage_and_the_run(capsys, tmp_path):
    """The GPU machine's script, run here on the CPU at a tiny budget: it records, trains,
    times the forward and profiles a demonstration run, and names the devices."""
    bench = _load("device_profile")
    out = tmp_path / "d.json"
    assert bench.main(["--task", "pendulum", "--episodes", "2", "--steps", "200",
                       "--eval-every", "100", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| train_1_epoch_s |" in text and "| part | ms per env step | share |" in text
    import json

    res = json.loads(out.read_text())
    assert res["devices"]["torch"] == "cpu" or res["devices"]["torch"] == "cuda"
    assert res["classifier_stage"]["forward_ms_per_frame_b64"] > 0
    assert res["run"]["steps"] == 200


def test_classifier_stage_records_once_per_worker_count_and_scores_each_arm(capsys, tmp_path,
                                                                           monkeypatch):
    import json

    import yaml

    preset = tmp_path / "tiny.yaml"
    preset.write_text(yaml.safe_dump({
        "name": "tiny", "tasks": ["pendulum"], "algorithms": ["sac"], "rewards": ["dense"],
        "seeds": [0], "steps": {"pendulum": 100}, "demos_train": 2, "demos_test": 1,
        "classifiers": ["fast"], "reward_classifiers": ["fast"],
        "classifier_train": {"epochs": 1}}))
    bench = _load("classifier_stage")
    out = tmp_path / "stage.json"
    monkeypatch.setattr(sys, "argv", [
        "classifier_stage.py", "--preset", str(preset), "--workers", "1", "--workers", "2",
        "--arm", "fast", "--arm", "fast:precise_bn_frames=64", "--json", str(out)])
    bench.main()
    text = capsys.readouterr().out
    assert "demonstrations, 2 worker(s):" in text and "(speed-up)" in text
    res = json.loads(out.read_text())
    prints = res["fingerprints"]
    assert prints["1"] == prints["2"] and len(prints["1"]) == 2  # train and test sets
    assert [a["arm"] for a in res["arms"]] == ["fast", "fast:precise_bn_frames=64"]
    assert all(0 <= a["accuracy"] <= 1 for a in res["arms"])
