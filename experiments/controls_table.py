"""The report's "does the reward matter?" table over the runs of several study folders:
a study's reward runs beside the controls that another study ran on the same seeds with
the same demonstrations and recipe (e.g. robot-fetch-close-v2's visual runs and the
controls of experiments/regimes/fetch-v2-controls.yaml).

    .venv/bin/python experiments/controls_table.py docs/results/robot/fetch-close-v2 \
        docs/results/controls/fetch-v2-controls

Reads each folder's ``runs/**/result.json`` (what ``visreward study run`` stores) and prints
the table of :func:`visreward.report.controls.controls_section`, with the arms' success
per seed above it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd


def gather(folders: list[Path]) -> pd.DataFrame:
    """Every demonstration run without refinement of ``folders``, as rows of
    ``results.csv`` (:func:`visreward.report.tables.result_row`)."""
    from visreward.report.tables import RESULT_COLUMNS, result_row

    rows = [result_row(p, folder / "runs") for folder in folders
            for p in sorted((folder / "runs").glob("**/result.json"))]
    df = pd.DataFrame(rows, columns=list(RESULT_COLUMNS))
    return df[(df.demo_ratio > 0) & (df.refine == "off")].reset_index(drop=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+", type=Path)
    args = p.parse_args(argv)
    from visreward.report.controls import arm_label, controls_section

    df = gather(args.folders)
    if df.empty:
        print("no demonstration runs in " + ", ".join(map(str, args.folders)))
        return 1
    df["arm"] = arm_label(df)
    piv = df.pivot_table(index=["task", "arm"], columns="seed", values="success_rate")
    print("| task | arm | " + " | ".join(f"seed {s}" for s in piv.columns) + " | mean |")
    print("|---|---|" + "---|" * (len(piv.columns) + 1))
    for (task, arm), row in piv.iterrows():
        cells = " | ".join("–" if v != v else f"{100 * v:.0f}" for v in row)
        print(f"| {task} | {arm} | {cells} | {100 * row.mean():.1f} |")
    print()
    print("\n".join(controls_section(df.drop(columns="arm"))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
