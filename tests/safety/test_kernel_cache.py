"""numba's disk cache of the package's kernels is stale when any kernel file changed."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hri_safety_gym import jit

pytestmark = pytest.mark.skipif(not jit.ENABLED, reason="numba is not enabled")

# Runs the far step's compiled call without physics (no steps, no mocap rows): it returns
# capsule_poses(endpoints), a kernel of another file (envs/human/kernels.py).
PROBE = """
import numpy as np
import hri_safety_gym.envs.mujoco_c as mujoco_c
assert mujoco_c.__file__.startswith({root!r}), mujoco_c.__file__
endpoints = np.zeros((1, 2, 3))
endpoints[0, 1, 2] = 1.0
views = (np.zeros(1, np.int32), np.full(1, 7, np.uint64), np.zeros(1, np.int64), np.uint64(7),
         np.zeros(1))
pos, _, status = mujoco_c.place_and_step(
    mujoco_c.FUNCTIONS, 0, 0, *views, np.zeros((1, 3)), np.zeros((1, 4)), np.zeros(0, np.int64),
    np.zeros(1, np.int32), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1),
    np.zeros(1), np.zeros((0, 4), np.int64), np.zeros((0, 7)), np.zeros((0, 2)), False, 0,
    endpoints)
print(pos[0, 2])
"""


def test_every_kernel_file_is_stamped():
    """KERNEL_FILES lists exactly the package's files that compile kernels."""
    root = Path(jit.PACKAGE_DIR)
    compiled = {path.relative_to(root).as_posix() for path in root.rglob("*.py")
                if re.search(r"^@jit\b", path.read_text(), re.MULTILINE)}
    assert compiled == set(jit.KERNEL_FILES)


def test_the_package_kernels_carry_the_stamp_of_all_kernel_files():
    from hri_safety_gym.envs import mujoco_c

    locator = mujoco_c.measure._cache._impl._locator
    assert locator.get_source_stamp() == jit.kernel_sources_stamp()


def test_an_edited_callee_in_another_file_is_recompiled(tmp_path):
    """The bug numba has (numba#1833): a cached kernel kept the old code of a kernel it
    calls from another file. Edit that callee in a copy of the package: the caller's result
    follows the edit."""
    copy = tmp_path / "hri_safety_gym"
    shutil.copytree(jit.PACKAGE_DIR, copy,
                    ignore=shutil.ignore_patterns("__pycache__", "policies", "motions"))
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": ""}

    def run() -> float:
        out = subprocess.run([sys.executable, "-c", PROBE.format(root=str(copy))], cwd=tmp_path,
                             env=env, capture_output=True, text=True, check=True)
        return float(out.stdout.split()[-1])

    assert run() == 0.5  # the capsule's midpoint, compiled and cached
    assert run() == 0.5  # loaded from the cache
    assert list(copy.rglob("mujoco_c.place_and_step-*.nbi"))
    callee = copy / "envs" / "human" / "kernels.py"
    text = callee.read_text()
    edited = text.replace("pos[i, j] = 0.5 * (endpoints[i, 0, j] + endpoints[i, 1, j])",
                          "pos[i, j] = 0.25 * (endpoints[i, 0, j] + endpoints[i, 1, j])")
    assert edited != text
    callee.write_text(edited)
    assert run() == 0.25
