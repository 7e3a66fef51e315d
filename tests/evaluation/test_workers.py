"""The process pool's workers end with their parent: a real command, signalled mid-run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import hri_safety_gym

pytestmark = [pytest.mark.skipif(not Path("/proc/self/stat").exists(),
                                 reason="reads the process table from /proc"),
              pytest.mark.slow]

COMMANDS = {
    "evaluate": ["evaluate", "--envs", "Setup1", "--methods", "none,M-4", "--episodes", "2"],
    "falsify": ["falsify", "--envs", "TC1", "--methods", "M-4", "--budget", "40", "--no-gif"],
}
"""Small runs that keep two workers busy for longer than the test waits."""


def _state(pid: int) -> tuple[str, int] | None:
    """(state letter, parent pid) of a process, None when it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return fields[0], int(fields[1])


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            state = _state(int(entry.name))
            if state is not None and state[1] == pid:
                found.append(int(entry.name))
    return found


def _running(pid: int) -> bool:
    state = _state(pid)
    return state is not None and state[0] not in "ZX"


def _wait(condition, seconds: float) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.1)
    return condition()


@pytest.mark.parametrize("command, signum, code", [
    ("evaluate", signal.SIGTERM, 128 + signal.SIGTERM),
    ("evaluate", signal.SIGINT, 128 + signal.SIGINT),
    ("evaluate", signal.SIGKILL, -signal.SIGKILL),
    ("falsify", signal.SIGTERM, 128 + signal.SIGTERM),
    ("falsify", signal.SIGKILL, -signal.SIGKILL),
])
def test_the_workers_end_when_their_parent_is_signalled(tmp_path, command, signum, code):
    root = str(Path(hri_safety_gym.__file__).resolve().parent.parent)
    env = {**os.environ, "PYTHONPATH": root, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    parent = subprocess.Popen(
        [sys.executable, "-m", "hri_safety_gym", *COMMANDS[command], "--workers", "2",
         "--quiet", "--out", str(tmp_path / "out")],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    workers: list[int] = []
    try:
        assert _wait(lambda: len(_children(parent.pid)) >= 2, 120.0), "no workers started"
        workers = _children(parent.pid)
        time.sleep(1.0)                           # into their first episodes
        parent.send_signal(signum)
        assert parent.wait(timeout=30.0) == code
        assert _wait(lambda: not any(map(_running, workers)), 5.0), \
            f"workers {[w for w in workers if _running(w)]} outlived their parent"
        if signum != signal.SIGKILL:
            assert parent.stderr.read().strip().splitlines()[-1] == \
                f"hri-safety-gym: {command} stopped by {signal.Signals(signum).name}"
    finally:
        for pid in [parent.pid, *workers]:        # whatever the test left running
            if _running(pid):
                os.kill(pid, signal.SIGKILL)
        parent.wait()
        parent.stderr.close()
