"""How long ``visreward --help`` takes, this checkout against a base commit, side by side.

Each side runs ``python -m visreward.cli --help`` in a fresh interpreter, ``--runs`` times,
the two sides in turn (A B A B ...) so that a drift of the machine's speed hits both; the
base's ``src/`` is exported with ``git archive`` and imported ahead of the installed package
(as ``versus_commit.py`` does). Prints each side's median wall seconds and the ratio.

    .venv/bin/python benchmarks/cli_startup.py --base af8187e [--runs 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ARGV = [sys.executable, "-m", "visreward.cli", "--help"]


def once(src: Path | None) -> float:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    t = time.perf_counter()
    subprocess.run(ARGV, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--base", required=True, help="the commit to compare with")
    p.add_argument("--runs", type=int, default=7)
    args = p.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from versus_commit import export_src

    with tempfile.TemporaryDirectory() as tmp:
        base_src = export_src(args.base, Path(tmp))
        once(None), once(base_src)  # warm the file cache
        here, base = [], []
        for _ in range(args.runs):
            here.append(once(None))
            base.append(once(base_src))
    h, b = statistics.median(here), statistics.median(base)
    print(f"visreward --help, median of {args.runs} (wall s): this checkout {h:.3f}, "
          f"{args.base} {b:.3f}; ratio {b / h:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
