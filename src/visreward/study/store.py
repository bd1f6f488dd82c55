"""The resumable study store: one folder per stage output and per run.

Layout under the study folder::

    study.json                         the config and provenance of the last invocation
    demos/<task>-train.h5, -test.h5    + <name>.hash: the config hash that made them
    classifiers/<task>-<arch>.pt       + .json (scores on the test demos) + .hash
    runs/<task>/<algo>/<reward>[@<arch>]/seed<N>/   a run folder (see agents.train); visual
                                       runs carry their classifier architecture
        result.json                    written last and atomically: the finished run
        failed.json                    the traceback of a failed attempt
        .lock                          held by the process training the run
    superseded/<date-time>/runs/...    runs made for an older config, kept aside (never
                                       deleted) by the `study run` that replaced them
    .lock                              held by the `study run` writing the folder
    results.csv                        all results in one table (the report reads it)
    report.md, tables/*.tex, curves.png
"""

from __future__ import annotations

import json
import shutil
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from visreward.errors import StoreError
from visreward.io import fsync_path, read_json, write_json_atomic, write_text_atomic


def _recorded_form(spec: Any) -> Any:
    """``spec``'s resolved hyperparameters as a run's ``config.json`` records them (through
    JSON), to compare with what a stored run recorded."""

    return json.loads(json.dumps(spec.hyperparams(), default=str))


@dataclass(frozen=True)
class Store:
    root: Path

    def demos(self, task: str, split: str) -> Path:
        return self.root / "demos" / f"{task}-{split}.h5"

    def classifier(self, task: str, arch: str) -> Path:
        return self.root / "classifiers" / f"{task}-{arch}.pt"

    def scores(self, task: str, arch: str) -> Path:
        return self.root / "classifiers" / f"{task}-{arch}.json"

    def run_dir(self, slug: str) -> Path:
        return self.root / "runs" / slug

    # -- stage hashes -------------------------------------------------------------------
    @staticmethod
    def matches(path: Path, digest: str) -> bool:
        return path.exists() and Store.digest_of(path) == digest

    @staticmethod
    def digest_of(path: Path) -> str:
        """The config hash that made ``path`` (empty when it has none)."""
        h = path.with_name(path.name + ".hash")
        return h.read_text().strip() if h.exists() else ""

    @staticmethod
    def stamp(path: Path, digest: str) -> None:
        write_text_atomic(path.with_name(path.name + ".hash"), digest)

    # -- runs ---------------------------------------------------------------------------
    def run_digest(
        self,
        spec: Any,
        eval_episodes: int,
        *,
        classifier_as: str | None = None,
        resolved: bool = True,
        hyperparams: dict[str, Any] | None = None,
    ) -> str:
        """Hash of what a run's result depends on: its spec, the resolved hyperparameters
        (the packaged YAML entry with the overrides applied, so an edit of a packaged
        entry makes its runs stale), the evaluation episodes and, for visual runs, the
        config hash of the classifier that rewards it. Package versions and the commit
        are recorded in the result, not hashed, and so is ``checkpoint_every``: it sets
        how often a run is saved, not what it learns.

        The classifier enters by its file name, not its path, so a study folder keeps its
        finished runs when it moves or is named by another path. ``classifier_as`` and
        ``resolved=False`` give the digests of results stored before those rules (see
        :meth:`accepts`); ``hyperparams`` stands for today's resolved ones (a stored run's
        recorded hyperparameters, to check a digest after its packaged entry changed)."""
        import hashlib

        from visreward.tasks import get_task

        clf = self.digest_of(Path(spec.classifier)) if spec.classifier else ""
        ident = spec.identity()
        if resolved:  # how often a run is saved does not change its result
            ident.pop("checkpoint_every", None)
        if spec.classifier:
            ident["classifier"] = (
                classifier_as if classifier_as is not None else Path(spec.classifier).name
            )
        parts: list[Any] = [ident, eval_episodes, clf]
        rev = get_task(spec.task).revision_tag
        if rev:  # appended only for revised tasks: older hashes stay valid
            parts.append(rev)
        if resolved:
            parts.append({"hyperparams": spec.hyperparams() if hyperparams is None
                          else hyperparams})
        if spec.refine != "off":  # how the classifier is refined
            from visreward.refine import RefineSettings

            settings = RefineSettings.from_options(spec.refine_options)
            parts.append({"refine_settings": settings.to_dict()})
        key = json.dumps(parts, sort_keys=True, default=str)
        return hashlib.sha256(key.encode()).hexdigest()[:16]

    def accepts(self, stored: dict[str, Any], spec: Any, eval_episodes: int) -> bool:
        """Whether a stored result is ``spec``'s at ``eval_episodes``. Results written
        before the digest covered the resolved hyperparameters (or when it hashed the
        classifier's path as then given) count when their digest checks out under the
        old rule and the hyperparameters their ``config.json`` recorded are today's."""

        digest = stored.get("digest")
        if digest == self.run_digest(spec, eval_episodes):
            return True
        legacy = {self.run_digest(spec, eval_episodes, resolved=False)}
        path = str((stored.get("spec") or {}).get("classifier") or "")
        if spec.classifier and Path(path).name == Path(spec.classifier).name:
            legacy.add(self.run_digest(spec, eval_episodes, classifier_as=path, resolved=False))
        if digest not in legacy:
            return False
        cfg = self.run_dir(spec.slug) / "config.json"
        try:
            recorded = read_json(cfg).get("hyperparams")
        except (OSError, StoreError):
            return False
        return bool(recorded == _recorded_form(spec))

    def stored_result(self, slug: str) -> dict[str, Any] | None:
        """The run's ``result.json``, or ``None`` when it has none or it is damaged."""
        try:
            d = read_json(self.run_dir(slug) / "result.json")
        except (OSError, StoreError):
            return None
        return d if isinstance(d, dict) else None

    def run_state(self, spec: Any, eval_episodes: int) -> tuple[str, str]:
        """``(state, digest)`` of ``spec``'s run. States:

        * ``done``: its result is for this spec (see :meth:`accepts`);
        * ``extend``: its result is for this spec at a smaller ``steps``: the run
          continues from its final checkpoint, its old result kept aside;
        * ``stale``: it holds a result, or an unfinished run, made for another config:
          kept aside under ``superseded/``, and the run starts afresh;
        * ``failed``, ``started`` (files but no result: running or interrupted; a damaged
          ``result.json`` counts here), ``queued``.
        """
        from dataclasses import replace

        digest = self.run_digest(spec, eval_episodes)
        d = self.run_dir(spec.slug)
        stored = self.stored_result(spec.slug)
        if stored is not None:
            if self.accepts(stored, spec, eval_episodes):
                return "done", digest
            old_steps = int((stored.get("spec") or {}).get("steps") or 0)
            if 0 < old_steps < spec.steps and self.accepts(
                stored, replace(spec, steps=old_steps), eval_episodes
            ) and (d / "checkpoints").is_dir():
                return "extend", digest
            return "stale", digest
        if (d / "failed.json").exists():
            return "failed", digest
        if d.exists() and any(p.name != ".lock" for p in d.iterdir()):
            return ("started" if self._same_unfinished(spec, d) else "stale"), digest
        return "queued", digest

    @staticmethod
    def _same_unfinished(spec: Any, d: Path) -> bool:
        """Whether an unfinished run folder was started for ``spec`` (up to its steps), with
        today's hyperparameters; a folder without ``config.json`` yet counts as the same."""
        from visreward.agents.train import same_spec

        try:
            cfg = read_json(d / "config.json")
        except FileNotFoundError:
            return True
        except (OSError, StoreError):
            return False
        same_hyperparams = cfg.get("hyperparams") == _recorded_form(spec)
        return same_spec(cfg.get("spec") or {}, spec) and same_hyperparams

    # -- keeping old work aside ---------------------------------------------------------
    def aside_dir(self, stamp: str) -> Path:
        """Where this invocation keeps superseded work: ``superseded/<stamp>/``."""
        return self.root / "superseded" / stamp

    def set_aside(self, slug: str, stamp: str) -> Path:
        """Move run ``slug``'s folder to ``superseded/<stamp>/runs/<slug>`` (nothing is
        deleted); the run then starts afresh."""
        src, dest = self.run_dir(slug), self.aside_dir(stamp) / "runs" / slug
        dest.parent.mkdir(parents=True, exist_ok=True)
        src.rename(dest)
        fsync_path(dest.parent)
        fsync_path(src.parent)
        return dest

    def keep_result_aside(self, slug: str, stamp: str) -> Path:
        """Copy a finished run's result files to ``superseded/<stamp>/runs/<slug>`` and
        remove its ``result.json``, so the run continues from its final checkpoint."""
        src, dest = self.run_dir(slug), self.aside_dir(stamp) / "runs" / slug
        dest.mkdir(parents=True, exist_ok=True)
        for name in ("result.json", "eval.json", "train.json", "config.json", "curve.csv",
                     "health.csv", "model.zip"):
            if (src / name).exists():
                shutil.copy2(src / name, dest / name)
        fsync_path(dest)
        (src / "result.json").unlink()
        fsync_path(src)
        return dest

    def record_failure(self, slug: str, exc: BaseException) -> None:
        d = self.run_dir(slug)
        d.mkdir(parents=True, exist_ok=True)
        write_json_atomic(
            d / "failed.json",
            {
                "slug": slug,
                "error": f"{type(exc).__name__}: {exc}",
                "traceback": "".join(traceback.format_exception(exc)),
            },
        )
