"""pytest plugin (entry point ``pytest11``): the ``hri_smoke`` fixture and marker.

In a user's test suite::

    @pytest.mark.hri_smoke
    def test_my_policy_is_safe(hri_smoke):
        result = hri_smoke(my_policy, method="M-4")
        assert result.passed, "\\n".join(result.failures)

``hri_smoke(policy, **kwargs)`` is :func:`hri_safety_gym.evaluation.smoke.run_smoke` with the
policy as its controller (a callable ``obs -> action``, an object with SB3's ``predict``, or None
for the scripted robot). Select these tests with ``pytest -m hri_smoke``.

pytest loads this module at its start in every suite of an environment with hri-safety-gym
installed, so the runner, the methods and the wrappers are imported only when a test asks for the
fixture.
"""

from __future__ import annotations

import pytest


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "hri_smoke: HRI safety smoke tests (hri-safety-gym)")


@pytest.fixture
def hri_smoke():
    """A function ``(policy=None, method="M-4", **run_smoke kwargs) -> SmokeResult``."""

    from hri_safety_gym.evaluation.smoke import run_smoke

    def run(policy=None, method: str = "M-4", **kwargs):
        return run_smoke(controller=policy, method=method, **kwargs)

    return run
