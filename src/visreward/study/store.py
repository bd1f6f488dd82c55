"""The resumable study store: one folder per stage output and per run.

Layout under the study folder::

    study.json                         the config and provenance of the last invocation
    demos/<task>-train.h5, -test.h5    + <name>.hash: the config hash that made them
    classifiers/<task>-<arch>.pt       + .json (scores on the test demos) + .hash
    runs/<task>/<algo>/<reward>[@<arch>]/seed<N>/   a run folder (see agents.train); visual
                                       runs carry their classifier architecture
        result.json                    written last and atomically: the finished run
        failed.json                    the traceback of a failed attempt
    results.csv                        all results in one table (the report reads it)
    report.md, tables/*.tex, curves.png
"""

from __future__ import annotations

import json
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from visreward.agents.spec import write_json_atomic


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
        h = path.with_name(path.name + ".hash")
        tmp = h.with_name(h.name + ".tmp")
        tmp.write_text(digest)
        tmp.replace(h)

    # -- runs ---------------------------------------------------------------------------
    def run_digest(
        self, spec: Any, eval_episodes: int, *, classifier_as: str | None = None
    ) -> str:
        """Hash of what a run's result depends on: its spec, the evaluation episodes and, for
        visual runs, the config hash of the classifier that rewards it. The classifier
        enters by its file name, not its path, so a study folder keeps its finished runs
        when it moves or is named by another path (absolute, or from another directory).
        ``classifier_as``: the path string to hash instead (results stored before this rule
        hashed the path as given, see :meth:`run_state`)."""
        import hashlib

        from visreward.tasks import get_task

        clf = self.digest_of(Path(spec.classifier)) if spec.classifier else ""
        ident = spec.identity()
        if spec.classifier:
            ident["classifier"] = (
                classifier_as if classifier_as is not None else Path(spec.classifier).name
            )
        parts = [ident, eval_episodes, clf]
        rev = get_task(spec.task).revision_tag
        if rev:  # appended only for revised tasks: older hashes stay valid
            parts.append(rev)
        key = json.dumps(parts, sort_keys=True, default=str)
        return hashlib.sha256(key.encode()).hexdigest()[:16]

    def run_state(self, spec: Any, eval_episodes: int) -> tuple[str, str]:
        """``(state, digest)`` of ``spec``'s run (see :meth:`state`). A visual result stored
        with the old digest, which hashed the classifier's path as then given, counts as
        done when that digest checks out against its own stored path and everything else
        (the spec, the episodes, the classifier's config hash) matches."""
        digest = self.run_digest(spec, eval_episodes)
        st = self.state(spec.slug, digest)
        if st == "stale" and spec.classifier:
            stored = json.loads((self.run_dir(spec.slug) / "result.json").read_text())
            path = str((stored.get("spec") or {}).get("classifier") or "")
            if Path(path).name == Path(spec.classifier).name and stored.get(
                "digest"
            ) == self.run_digest(spec, eval_episodes, classifier_as=path):
                st = "done"
        return st, digest

    def state(self, slug: str, digest: str | None = None) -> str:
        """'done', 'stale' (done, but for another config), 'failed', 'started' (files but no
        result: running or interrupted) or 'queued'."""
        d = self.run_dir(slug)
        if (d / "result.json").exists():
            if digest is None:
                return "done"
            return (
                "done"
                if json.loads((d / "result.json").read_text()).get("digest") == digest
                else "stale"
            )
        if (d / "failed.json").exists():
            return "failed"
        if d.exists() and any(d.iterdir()):
            return "started"
        return "queued"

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
