"""`visreward classifier train / evaluate` end to end on real Pendulum demos."""

import json

from visreward.cli import main
from visreward.demos.collect import collect
from visreward.demos.dataset import save_dataset
from visreward.tasks import get_task


def test_classifier_train_and_evaluate_cli(tmp_path, capsys):
    task = get_task("pendulum")
    train = save_dataset(collect(task, 2, seed=0, random_episodes=1, progress=False),
                         tmp_path / "train.h5")
    test = save_dataset(collect(task, 1, seed=1_000_000, progress=False), tmp_path / "test.h5")
    out = tmp_path / "models" / "pendulum-fast.pt"
    assert main(["classifier", "train", "--task", "pendulum", "--arch", "fast", "--train",
                 str(train), "--test", str(test), "--out", str(out), "epochs=1",
                 "progress_bar=false"]) == 0
    scores = json.loads(out.with_suffix(".json").read_text())
    for key in ("accuracy", "precision", "recall", "f1", "roc_auc", "pr_auc", "brier", "ece"):
        assert key in scores
    assert "| pendulum |" in out.with_suffix(".md").read_text()
    capsys.readouterr()
    assert main(["classifier", "evaluate", str(out), "--demos", str(test)]) == 0
    assert json.loads(capsys.readouterr().out)["task"] == "pendulum"
    # demos of another task are refused before any training
    assert main(["classifier", "train", "--task", "reacher", "--arch", "fast", "--train",
                 str(train), "--test", str(test), "--out", str(tmp_path / "r.pt")]) == 2
    assert "of task 'pendulum', not 'reacher'" in capsys.readouterr().err
    assert not (tmp_path / "r.pt").exists()
    assert main(["classifier", "train", "--task", "pendulum", "--arch", "tcnnn", "--train",
                 str(train), "--test", str(test), "--out", str(tmp_path / "t.pt")]) == 2
    assert "Did you mean 'tcnn'" in capsys.readouterr().err
