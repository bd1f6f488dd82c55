"""Gymnasium-Robotics' import notice about its Adroit envs (which visreward does not use) is
kept off visreward's stderr; whatever else the import prints still shows."""

import os
import subprocess
import sys

from visreward.tasks import base


def test_no_command_prints_the_adroit_notice():
    """A fresh process (the package imported for the first time, as by every command) lists
    the tasks and makes a Fetch env, which imports gymnasium-robotics: nothing on stderr
    names the Adroit envs."""
    code = ("from visreward.cli import main\n"
            "assert main(['tasks']) == 0\n"
            "from visreward.tasks import get_task\n"
            "get_task('fetch-reach').make_env(render=False).close()\n"
            "import gymnasium_robotics\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "MUJOCO_GL": "egl"}, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "fetch-reach" in out.stdout
    assert "AdroitHand" not in out.stderr and "reward functions" not in out.stderr


def test_the_import_passes_on_what_else_it_prints(tmp_path, monkeypatch, capsys):
    """A stand-in gymnasium_robotics that prints the notice and another line: the other
    line reaches stderr, the notice does not."""
    (tmp_path / "gymnasium_robotics.py").write_text(
        "import sys\n"
        f"print({base.ROBOTICS_NOTICE + ' in v1.2.1 without an environment version.'!r}, "
        "file=sys.stderr)\n"
        "print('something else went wrong', file=sys.stderr)\n")
    real = sys.modules.pop("gymnasium_robotics", None)
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        module = base._import_robotics()
        assert module.__file__ == str(tmp_path / "gymnasium_robotics.py")
    finally:
        sys.modules.pop("gymnasium_robotics", None)
        if real is not None:
            sys.modules["gymnasium_robotics"] = real
    assert capsys.readouterr().err == "something else went wrong\n"
