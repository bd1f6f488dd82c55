"""Behaviour unchanged: the committed studies under docs/results/robot/ keep their hashes.

Each stored run's ``result.json`` holds the digest its study computed
(:meth:`visreward.study.store.Store.run_digest`: the spec, the resolved hyperparameters, the
evaluation budget and the classifier's config hash). Recomputed by today's code from the
stored spec, it must be the same, or every stored run of that study would be redone as
stale. A change that means to alter what a run does (a packaged entry, a task's revision)
fails here too: say so, and rerun or mark the stored study. A study's ``superseded.json``
marks it: the hyperparameter keys whose packaged values changed on purpose since it ran
(``keys``), the commit (``since``) and why. Its runs whose resolved hyperparameters differ
from today's only in those keys pass when their digest checks out with the
hyperparameters their ``config.json`` recorded (the hash rule itself unchanged).
"""

import shutil
from pathlib import Path

import pytest

from visreward.agents import RunSpec
from visreward.io import read_json
from visreward.study.store import Store

ROOT = Path(__file__).resolve().parents[2]
STUDIES = sorted(p.parent for p in (ROOT / "docs" / "results" / "robot").glob("*/study.json"))


def stored_runs(study: Path) -> list[Path]:
    return sorted((study / "runs").glob("**/result.json"))


@pytest.mark.parametrize("study", STUDIES, ids=[s.name for s in STUDIES])
def test_stored_runs_keep_their_digests(study: Path) -> None:
    eval_episodes = int(read_json(study / "study.json")["config"]["eval_episodes"])
    runs = stored_runs(study)
    assert runs, f"{study} holds no stored run"
    marker = study / "superseded.json"
    superseded = set(read_json(marker)["keys"]) if marker.exists() else set()
    for path in runs:
        result = read_json(path)
        spec = RunSpec.from_dict(result["spec"])
        if spec.classifier:  # the stored classifier's config hash sits in the fixture
            name = Path(spec.classifier).name
            spec = spec.__class__.from_dict({**spec.to_dict(),
                                             "classifier": str(study / "classifiers" / name)})
        recorded = read_json(path.parent / "config.json")["hyperparams"]
        changed = changed_keys(recorded, spec.hyperparams())
        assert changed <= superseded, (
            f"{path}: packaged hyperparameters {sorted(changed - superseded)} changed since "
            f"this run; rerun the study or name them in {marker.name}")
        digest = Store(study).run_digest(spec, eval_episodes,
                                         hyperparams=recorded if changed else None)
        assert digest == result["digest"], path


def changed_keys(recorded: dict, today: dict) -> set[str]:
    return {k for k in recorded.keys() | today.keys() if recorded.get(k) != today.get(k)}


def test_a_changed_entry_fails_unless_the_study_names_it(tmp_path) -> None:
    """An entry edit not named in superseded.json fails; named, it passes."""
    study = tmp_path / "reacher"
    shutil.copytree(ROOT / "docs/results/robot/reacher", study)
    (study / "superseded.json").unlink()
    with pytest.raises(AssertionError, match="bc_pretrain_steps"):
        test_stored_runs_keep_their_digests(study)
    (study / "superseded.json").write_text('{"keys": ["bc_weight", "bc_pretrain_steps", '
                                           '"learning_starts"]}')
    test_stored_runs_keep_their_digests(study)


def test_the_fixtures_are_there() -> None:
    assert {s.name for s in STUDIES} >= {"fetch", "reacher"}
