"""Use it in your CI: a minimal smoke test of a controller (this file runs in hri-safety-gym's CI).

Copy it into your test suite and replace ``my_controller`` by your policy: a callable
``obs -> action`` (joint velocities, rad/s) or an object with Stable-Baselines3's ``predict``.
"""

import pytest

from hri_safety_gym.envs import latest_id


def my_controller(obs):
    """A controller that keeps the robot still (replace it by yours)."""
    import numpy as np

    return np.zeros(16, dtype=np.float32)


@pytest.mark.hri_smoke
def test_my_controller_is_safe(hri_smoke):
    result = hri_smoke(my_controller, method="M-4", envs=[latest_id("TC1"), latest_id("TC5")])
    assert result.passed, "\n".join(result.failures)
