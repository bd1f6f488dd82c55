"""Behaviour unchanged: the committed studies under docs/results/robot/ keep their hashes.

Each stored run's ``result.json`` holds the digest its study computed
(:meth:`visreward.study.store.Store.run_digest`: the spec, the resolved hyperparameters, the
evaluation budget and the classifier's config hash). Recomputed by today's code from the
stored spec, it must be the same, or every stored run of that study would be redone as
stale. A change that means to alter what a run does (a packaged entry, a task's revision)
fails here too: say so, and rerun or mark the stored study.
"""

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
    for path in runs:
        result = read_json(path)
        spec = RunSpec.from_dict(result["spec"])
        if spec.classifier:  # the stored classifier's config hash sits in the fixture
            name = Path(spec.classifier).name
            spec = spec.__class__.from_dict({**spec.to_dict(),
                                             "classifier": str(study / "classifiers" / name)})
        assert Store(study).run_digest(spec, eval_episodes) == result["digest"], path


def test_the_fixtures_are_there() -> None:
    assert {s.name for s in STUDIES} >= {"fetch", "reacher"}
