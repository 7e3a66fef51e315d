"""The compiled kernels (numba) and the pure-numpy paths give the same results."""

import numpy as np
import pytest

from hri_safety_gym import jit
from hri_safety_gym.safety import (
    AVMFilter,
    DistanceScalingFilter,
    GVMFilter,
    SafetyIndex,
    SIParams,
    StopInWorkspaceFilter,
    kernels,
)
from hri_safety_gym.safety.geometry import _grid_distances_numpy
from tests.reference.states import approach_state, random_state

pytestmark = pytest.mark.skipif(
    not jit.ENABLED, reason="numba kernels off (numba not installed or NUMBA_DISABLE_JIT)")

FILTERS = {
    "M-4": AVMFilter(), "M-3": AVMFilter(points="closest"),
    "M-4-hv": AVMFilter(use_human_velocity=True),
    "M-3-hv": AVMFilter(points="closest", use_human_velocity=True),
    "M-1": StopInWorkspaceFilter(), "M-1-all": StopInWorkspaceFilter(points="all"),
    "M-2": DistanceScalingFilter(), "M-2-all": DistanceScalingFilter(points="all"),
    "GVM-SI": GVMFilter(SafetyIndex()),
    "GVM-SI-max-danger": GVMFilter(SafetyIndex(SIParams(sample_selection="max_danger"))),
}


BINDING = ("binding_pair", "binding_limit", "binding_speed")


def _states(seed, n_random=300, n_approach=40):
    rng = np.random.default_rng(seed)
    for _ in range(n_random):
        state = random_state(rng, int(rng.integers(0, 5)), int(rng.integers(0, 5)),
                             spread=0.5)
        yield state, rng.normal(size=state.n_joints) * rng.choice([0.0, 0.3, 3.0])
    for _ in range(n_approach):
        yield approach_state(rng)


def _both(monkeypatch, fn, *args):
    """fn(*args) with the kernels, then with the numpy paths."""
    compiled = fn(*args)
    with monkeypatch.context() as m:
        m.setattr(jit, "ENABLED", False)
        return compiled, fn(*args)


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=1e-12, abs=1e-12)
    return a == b


@pytest.mark.parametrize("name", list(FILTERS))
def test_compiled_and_numpy_filters_agree(monkeypatch, name):
    flt = FILTERS[name]
    for state, qdot in _states(len(name)):
        fast, slow = _both(monkeypatch, flt.scale, state, qdot, 0.01)
        assert fast.scale == pytest.approx(slow.scale, abs=1e-12)
        assert fast.diagnostics.keys() == slow.diagnostics.keys()
        # at s = 0 several pairs may stop the robot (f = 0 up to rounding): which one
        # is reported depends on the last bit of the clearances
        tied = BINDING if fast.scale < 1e-9 and name.startswith("M-") else ()
        for key, value in fast.diagnostics.items():
            assert key in tied or _same(value, slow.diagnostics[key]), (
                name, key, value, slow.diagnostics[key])


def test_compiled_and_numpy_geometry_and_pruned_si_agree(monkeypatch):
    metric = SafetyIndex()
    for state, qdot in _states(3, n_random=100):
        t, d2 = kernels.grid_distances(state.robot_points, state.human_segments)
        t_np, d2_np = _grid_distances_numpy(state.robot_points, state.human_segments)
        np.testing.assert_allclose(t, t_np, atol=1e-12)
        np.testing.assert_allclose(d2, d2_np, atol=1e-12)
        qdots = np.linspace(0.05, 1.0, 5)[:, None] * qdot
        fast, slow = _both(monkeypatch, metric.evaluate_many, state, qdots, 0.01, -0.8)
        np.testing.assert_allclose(fast, slow, atol=1e-12)
