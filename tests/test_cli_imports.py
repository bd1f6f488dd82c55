"""The CLI's parser (``visreward --help``, every ``--help``, a bad argument's error) needs no
deep-learning library: those are imported by the commands that use them."""

import subprocess
import sys

HEAVY = ("torch", "stable_baselines3", "jax", "sklearn", "mujoco")


def test_the_parser_imports_no_deep_learning_library():
    code = ("import sys; from visreward.cli import build_parser; "
            "p = build_parser(); p.format_help(); "
            "[a.choices[c].format_help() for a in p._subparsers._group_actions "
            " for c in a.choices]; "
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]", out
