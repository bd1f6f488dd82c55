"""The report's paired Wilcoxon tests: scipy's ``wilcoxon`` against the report's own sign-flip
test, side by side on the same pairs, with their p-values compared.

A study's pairs are success rates in hundredths, so they hold ties, and scipy (method
``auto``) runs an exact permutation test over all 2^n sign flips for n <= 13, evaluating
each flip in Python. ``visreward.report.stats`` computes the same test in one array
(``_sign_flip_test``). This prints each pair set's n, both p-values, and the seconds each
took, then the ratio.

    .venv/bin/python benchmarks/report_stats.py --n 6 9 12 13 --repeat 3
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from scipy import stats


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--n", type=int, nargs="+", default=[6, 9, 12, 13],
                   help="pairs per test (a report's cells x seeds)")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    from visreward.report.stats import _sign_flip_test, _ties_or_zeros

    rng = np.random.default_rng(a.seed)
    print("| n | p (scipy) | p (report) | scipy [s] | report [s] | ratio |")
    print("|---|---|---|---|---|---|")
    total = [0.0, 0.0]
    for n in a.n:
        x, y = rng.integers(0, 101, n) / 100, rng.integers(0, 101, n) / 100
        x[0] = y[0]  # a zero difference, as a study's pairs of 100% and 100% give
        assert _ties_or_zeros(x - y)
        times = [[], []]
        for _ in range(a.repeat):  # the two side by side, alternating
            t = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ref = float(stats.wilcoxon(x, y).pvalue)
            times[0].append(time.perf_counter() - t)
            t = time.perf_counter()
            got, _ = _sign_flip_test(x - y)
            times[1].append(time.perf_counter() - t)
        s, r = (float(np.median(v)) for v in times)
        total[0], total[1] = total[0] + s, total[1] + r
        print(f"| {n} | {ref:.6g} | {got:.6g} | {s:.4f} | {r:.5f} | {s / r:.0f}x |")
        if got != ref:
            raise SystemExit(f"n={n}: the p-values differ ({got!r} against scipy's {ref!r})")
    print(f"all: scipy {total[0]:.3f} s, the report's {total[1]:.4f} s: "
          f"{total[0] / total[1]:.0f}x; the p-values equal to the last bit")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
