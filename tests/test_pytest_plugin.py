"""The pytest plugin costs a test suite nothing at pytest's start: loading it imports neither the
runner, the methods nor the wrappers (the ``hri_smoke`` fixture imports them when asked for).
Checked in a fresh interpreter, by the modules imported."""

from __future__ import annotations

import json
import subprocess
import sys

LAZY = ("hri_safety_gym.evaluation.runner", "hri_safety_gym.evaluation.smoke",
        "hri_safety_gym.methods", "hri_safety_gym.wrappers", "mujoco")


def test_loading_the_plugin_imports_no_runner_methods_or_wrappers():
    code = ("import json, sys, hri_safety_gym.pytest_plugin; "
            f"print(json.dumps([m for m in {LAZY!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert json.loads(out.stdout) == []
