"""The paper's Table 2 layout: classifier metrics per task and architecture, ours beside the
paper's."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from visreward.classifiers.metrics import METRIC_NAMES
from visreward.io import write_text_atomic
from visreward.report.paper import PAPER_TABLE2, PAPER_TASK_ORDER


def _mean_metrics(entry: Mapping[str, Any] | Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """One metrics dict, or the NaN-aware mean of several (e.g. one per seed)."""
    entries = [entry] if isinstance(entry, Mapping) else list(entry)
    out = {}
    for k in METRIC_NAMES:
        vals = [float(e[k]) for e in entries if k in e]
        finite = [v for v in vals if not math.isnan(v)]
        out[k] = float(np.mean(finite)) if finite else math.nan
    return out


def _fmt(v: float | None) -> str:
    return "–" if v is None or math.isnan(v) else f"{v:.3f}"


TABLE2_COLUMNS = (("accuracy", "ACC"), ("precision", "Precision"), ("recall", "Recall"),
                  ("f1", "F1"), ("roc_auc", "ROC AUC"), ("pr_auc", "PR-AUC"))


def table2_markdown(results: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown in the layout of the paper's classifier table.

    Args:
        results: task -> architecture -> metrics dict (or a list of them, averaged), e.g.
            ``{"reacher": {"cnn": evaluate_classifier(...), "tcnn": ..., "fast": ...}}``.

    Rows are tasks (paper order first) and their average; CNN and T-CNN column groups come
    side by side, then each other architecture (``fast``...) in its own group. Cells read
    ``ours (paper)`` where the paper reports a value; the paper's "AUC" is its PR-AUC.
    """
    tasks = [t for t in PAPER_TASK_ORDER if t in results]
    tasks += sorted(t for t in results if t not in PAPER_TASK_ORDER)
    archs = [a for a in ("cnn", "tcnn") if any(a in results[t] for t in tasks)]
    archs += sorted({a for t in tasks for a in results[t]} - set(archs))
    names = {"cnn": "CNN", "tcnn": "T-CNN"}
    head = ["Task"] + [f"{names.get(a, a)} {label}" for a in archs for _, label in TABLE2_COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    ours: dict[str, dict[str, list[float]]] = {a: {k: [] for k, _ in TABLE2_COLUMNS}
                                               for a in archs}
    paper: dict[str, dict[str, list[float]]] = {a: {k: [] for k, _ in TABLE2_COLUMNS}
                                                for a in archs}

    def cell(v: float, ref: float | None) -> str:
        return _fmt(v) if ref is None else f"{_fmt(v)} ({_fmt(ref)})"

    for t in tasks:
        row = [t]
        for a in archs:
            m = _mean_metrics(results[t][a]) if a in results[t] else {}
            ref = PAPER_TABLE2.get(t, {}).get(a, {})
            for k, _ in TABLE2_COLUMNS:
                v = m.get(k, math.nan)
                ours[a][k].append(v)
                if k in ref:
                    paper[a][k].append(ref[k])
                row.append(cell(v, ref.get(k)))
        lines.append("| " + " | ".join(row) + " |")
    avg = ["**Average**"]
    for a in archs:
        for k, _ in TABLE2_COLUMNS:
            vals = [v for v in ours[a][k] if not math.isnan(v)]
            mean = float(np.mean(vals)) if vals else math.nan
            refs = paper[a][k]
            avg.append(cell(mean, float(np.mean(refs)) if len(refs) == len(tasks) else None))
    lines.append("| " + " | ".join(avg) + " |")
    lines += ["", "Cells: ours (paper). The paper's \"AUC\" is the area under the "
              "precision-recall curve (average precision), so it is compared with PR-AUC; "
              "the paper reports no ROC AUC. Paper averages are shown only when every row "
              "has a paper value."]
    return "\n".join(lines) + "\n"


def write_table2(results: Mapping[str, Mapping[str, Any]], path: str | os.PathLike[str]) -> Path:
    """Write :func:`table2_markdown` of ``results`` to ``path`` (Markdown); returns the path."""
    path = Path(path)
    write_text_atomic(path, table2_markdown(results))
    return path
