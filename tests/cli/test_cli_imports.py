"""``hri-safety-gym --help`` and ``list`` load no simulator: parsing the command line
and listing the ids import neither MuJoCo nor dm_control (nor torch). Checked in a fresh
interpreter, by the modules imported, not by time."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("mujoco", "dm_control", "torch", "stable_baselines3", "ray")

_PROBE = """
import contextlib, io, json, sys
from hri_safety_gym.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        main({argv!r})
    except SystemExit:
        pass
print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)))
"""


@pytest.mark.parametrize("argv", [["--help"], ["list"], ["evaluate", "--help"],
                                  ["stress", "--help"], ["falsify", "--help"],
                                  ["train", "--help"], ["train-table", "--help"],
                                  ["calibrate-fair", "--help"]])
def test_the_command_line_loads_no_simulator(argv):
    out = subprocess.run([sys.executable, "-c", _PROBE.format(argv=argv, heavy=HEAVY)],
                         capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
