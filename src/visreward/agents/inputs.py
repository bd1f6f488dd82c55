"""What a run reads before its folder is made: the demonstrations that go into the
learner's replay buffer (``demo_ratio``) and those a refining run takes its positives from,
each checked and prepared so that a bad input fails before any file is written."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from visreward.agents.demo_buffer import (
    DEFAULT_DEMO_KINDS,
    DemoScorer,
    DemoTransitions,
    demo_transitions,
    oracle_demo_rewards,
    select_episodes,
)
from visreward.agents.demo_starts import StartPath, start_paths
from visreward.agents.spec import RunSpec
from visreward.classifiers.data import progress_targets
from visreward.errors import ConfigError, warn
from visreward.refine import OnlineClassifier, RefineSettings
from visreward.refine.callback import DemoEmbeddings
from visreward.rewards import get_reward
from visreward.rewards.base import FrameClassifier
from visreward.tasks import get_task


def demos_path(spec: RunSpec, classifier: FrameClassifier | None, demos: str | None,
               purpose: str) -> str:
    """The demonstrations a run reads for ``purpose``: ``spec.demos``, else ``demos`` (a
    study's own), else the training data recorded in the classifier; one clear error when
    none is given or the file is not readable."""
    recorded = getattr(classifier, "metadata", {}).get("train_data") if classifier else None
    path = spec.demos or demos or recorded
    if not path:
        whose = (f"{spec.classifier!r} records no training data path" if spec.classifier
                 else f"reward {spec.reward!r} has no classifier to take them from")
        raise ConfigError(f"{purpose} needs demonstrations: pass --demos PATH ({whose})")
    if not Path(path).is_file():
        where = ("given with --demos" if spec.demos or demos
                 else f"recorded in {spec.classifier!r}")
        raise ConfigError(f"{purpose} needs demonstrations: {str(path)!r} ({where}) is not "
                          f"a readable file; pass --demos PATH")
    return str(path)


def load_task_demos(path: str, task_name: str) -> Any:
    from visreward.demos.dataset import load_dataset

    ds = load_dataset(path)
    if ds.task_name != task_name:
        raise ConfigError(f"--demos {path!r} holds task {ds.task_name!r}, not {task_name!r}")
    return ds


@dataclass
class LearnerDemos:
    """A demonstration run's transitions and where they came from (made before its folder
    is); ``scorer`` rescores their frames with the live classifier (visual rewards)."""

    transitions: DemoTransitions
    rewards: np.ndarray
    scorer: DemoScorer | None
    path: str
    sha256: str
    kinds: tuple[str, ...]
    starts: tuple[StartPath, ...] = ()
    """The successful episodes' replayable paths (``demo_start_share``)."""

    def record(self) -> dict[str, Any]:
        return {"demos": self.path, "demos_sha256": self.sha256, "kinds": list(self.kinds),
                "episodes": self.transitions.episodes, "transitions": len(self.transitions),
                "first_step_dropped": self.transitions.dropped_first}


def prepare_learner_demos(spec: RunSpec, classifier: FrameClassifier | None = None,
                          demos: str | None = None) -> LearnerDemos:
    """Load and check a ``demo_ratio`` run's demonstrations and score them with the run's
    reward (a visual reward through the classifier, never an oracle field)."""
    path = demos_path(spec, classifier, demos, f"demo_ratio {spec.demo_ratio}")
    task = get_task(spec.task, threshold=spec.threshold)
    ds = load_task_demos(path, task.name)
    kinds = tuple(spec.demo_kinds or DEFAULT_DEMO_KINDS)
    tr = demo_transitions(ds, kinds, spec.demo_episodes)
    if tr.dropped_first:
        warn(f"{tr.dropped_first} demonstration episode(s) in {path!r} were recorded before "
             f"the reset observation was stored: their first step is left out")
    reward = get_reward(spec.reward)
    scale = float(spec.hyperparams().get("reward_scale", 1))
    scorer = None
    if reward.visual:
        assert classifier is not None
        scorer = DemoScorer(tr.frames, reward, classifier, scale)
        rewards = scorer.rewards()
    elif reward.constant is not None:  # a control: no measure read
        rewards = np.full(len(tr), reward.constant * scale, np.float32)
    else:
        rewards = oracle_demo_rewards(tr, reward, task) * scale
    starts = start_paths(select_episodes(ds, kinds, spec.demo_episodes))
    return LearnerDemos(tr, rewards, scorer, path, ds.fingerprint(), kinds, starts)


@dataclass
class RefinementSetup:
    """What a refining run needs, made before its folder is: the live classifier, the
    demonstrations' embeddings and where the demonstrations came from."""

    clf: OnlineClassifier
    demos: DemoEmbeddings
    demos_path: str
    demos_sha256: str


def prepare_refinement(spec: RunSpec, classifier: FrameClassifier,
                       demos: str | None = None) -> RefinementSetup:
    """Load the demonstrations a refining run takes its positives from (``spec.demos``, else
    ``demos``, else the path recorded in the classifier), check them, embed their frames."""
    from visreward.classifiers import SuccessClassifier

    assert isinstance(classifier, SuccessClassifier)
    path = demos_path(spec, classifier, demos, f"refine {spec.refine!r}")
    ds = load_task_demos(path, get_task(spec.task).name)
    fs = ds.frame_set()
    if not fs.success.any():
        raise ConfigError(f"--demos {str(path)!r} has no success frame: refinement takes its "
                          f"positives from them")
    sha = ds.fingerprint()
    if classifier.metadata.get("data_sha256") and sha != classifier.metadata["data_sha256"]:
        warn(f"the demonstrations {str(path)!r} are not the ones {spec.classifier!r} was "
             f"trained on (their fingerprints differ)")
    settings = RefineSettings.from_options(spec.refine_options)
    head = get_reward(spec.reward).head
    progress = None
    if head == "progress":  # the targets the progress head was trained on
        progress = progress_targets(fs, classifier.progress_target)
    clf = OnlineClassifier(classifier, settings, head=head).warm_up()
    embeddings = DemoEmbeddings.of(clf, fs.frames, fs.success, progress)
    return RefinementSetup(clf, embeddings, str(path), sha)
