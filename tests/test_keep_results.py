"""scripts/keep_results.sh keeps a study's result files and nothing heavier, and never
writes into a folder that already holds files."""

from __future__ import annotations

import subprocess
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "keep_results.sh"
KEPT = ["report.md", "results.csv", "study.json", "curves-demos.png",
        "classifiers/task-tcnn.json", "classifiers/task-tcnn.pt.hash",
        "demos/task-train.h5.hash", "runs/task/sac/dense/seed0/config.json",
        "runs/task/sac/dense/seed0/curve.csv", "runs/task/sac/dense/seed0/eval.json",
        "runs/task/sac/dense/seed0/result.json"]
LEFT = ["classifiers/task-tcnn.pt", "demos/task-train.h5", "runs/task/sac/dense/seed0/model.zip",
        "runs/task/sac/dense/seed0/checkpoints/step-000005000/config.json",
        "runs/task/sac/dense/seed0/tb/run_1/events", "study.log"]


def keep(src: Path, dst: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["bash", str(SCRIPT), str(src), str(dst)], capture_output=True,
                          text=True, check=False)


def test_keeps_result_files_only_and_refuses_a_full_destination(tmp_path: Path) -> None:
    src = tmp_path / "study"
    for name in KEPT + LEFT:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        (src / name).write_text(name)
    dst = tmp_path / "docs" / "kept"
    done = keep(src, dst)
    assert done.returncode == 0, done.stderr
    assert sorted(str(p.relative_to(dst)) for p in dst.rglob("*") if p.is_file()) == sorted(KEPT)
    assert (dst / "report.md").read_text() == "report.md"
    again = keep(src, dst)
    assert again.returncode == 2 and "already holds files" in again.stderr
    assert keep(tmp_path / "missing", tmp_path / "new").returncode == 2
