"""GVM (Alg. 4) against the literal linear scan, for every shipped metric; pruning exactness."""

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hri_safety_gym import jit
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.methods import make_method
from hri_safety_gym.safety import (
    AVMFilter,
    AVMMetric,
    AVMParams,
    GVMFilter,
    PFLParams,
    PowerForceMetric,
    SafetyIndex,
    SeparationMonitoringMetric,
    SIParams,
    SSMParams,
)
from hri_safety_gym.safety.geometry import with_geometry
from tests.reference import literal_gvm as lg
from tests.reference.states import approach_state, random_state

CASES = {
    "SI": (lambda: SafetyIndex(), lambda: lg.hse_si(SIParams()), 300),
    "AVM": (lambda: AVMMetric(), lambda: lg.hse_avm(AVMParams()), 1500),
    "AVM-hv": (lambda: AVMMetric(use_human_velocity=True),
               lambda: lg.hse_avm(AVMParams(), True), 1000),
    "SSM": (lambda: SeparationMonitoringMetric(), lambda: lg.hse_ssm(SSMParams()), 1000),
    "SSM-measured": (lambda: SeparationMonitoringMetric(SSMParams(human_speed="measured")),
                     lambda: lg.hse_ssm(SSMParams(human_speed="measured")), 1000),
    "PFL": (lambda: PowerForceMetric(), lambda: lg.hse_pfl(PFLParams(), 0.01), 1000),
}


@pytest.mark.parametrize("name", list(CASES))
def test_gvm_equals_the_linear_scan(name):
    make_metric, make_hse, n_states = CASES[name]
    metric, hse = make_metric(), make_hse()
    flt = GVMFilter(metric)
    rng = np.random.default_rng(len(name))
    for i in range(n_states):
        state = random_state(rng, int(rng.integers(1, 3)), int(rng.integers(1, 4)),
                             spread=0.6 if name != "SSM" else 1.6)
        qdot = rng.normal(size=state.n_joints) * rng.choice([0.3, 1.0, 3.0])
        result = flt.scale(state, qdot, 0.01)
        literal = lg.gvm(state, list(qdot), hse, flt.threshold)
        assert result.scale == pytest.approx(literal, abs=1e-9), (name, i)
        if result.scale > 0:
            assert metric.evaluate(state, result.scale * qdot, 0.01) >= flt.threshold


@pytest.mark.parametrize("name", ["SI", "AVM", "SSM", "PFL"])
def test_gvm_axis_geometry_equals_the_linear_scan(name):
    make_metric, make_hse, _ = CASES[name]
    metric = type(make_metric())(geometry="axis")
    flt, hse = GVMFilter(metric), make_hse()
    rng = np.random.default_rng(len(name) + 7)
    for i in range(150):
        state = random_state(rng, int(rng.integers(1, 3)), int(rng.integers(1, 4)),
                             spread=0.6 if name != "SSM" else 1.6)
        qdot = rng.normal(size=state.n_joints) * rng.choice([0.3, 1.0, 3.0])
        literal = lg.gvm(state, list(qdot), hse, flt.threshold, geometry="axis")
        assert flt.scale(state, qdot, 0.01).scale == pytest.approx(literal, abs=1e-9), (name, i)


def test_gvm_si_equals_the_scan_on_approach_states():
    flt, hse = GVMFilter(SafetyIndex()), lg.hse_si(SIParams())
    rng = np.random.default_rng(11)
    seen = set()
    for _ in range(12):
        state, qdot = approach_state(rng, m=4, n=6, k=5)
        result = flt.scale(state, qdot, 0.01)
        assert result.scale == pytest.approx(lg.gvm(state, list(qdot), hse, -0.8), abs=1e-9)
        seen.add(round(result.scale, 2))
    assert len(seen) > 1


def test_pruned_evaluation_is_exact_below_the_threshold():
    metric = SafetyIndex()
    rng = np.random.default_rng(5)
    for _ in range(200):
        state, qdot = approach_state(rng)
        qdots = np.linspace(0.05, 1.0, 20)[:, None] * qdot
        exact = metric.evaluate_many(state, qdots, 0.01)
        pruned = metric.evaluate_many(state, qdots, 0.01, threshold=-0.8)
        below = exact < -0.8
        np.testing.assert_allclose(pruned[below], exact[below], atol=1e-12)
        assert np.all(pruned[~below] >= -0.8)
        assert np.all(pruned <= exact + 1e-12)       # bounds never overstate safety


def test_gvm_with_the_avm_metric_rounds_avm_down_to_the_grid():
    rng = np.random.default_rng(6)
    gvm, avm = GVMFilter(AVMMetric(), k=0.05), AVMFilter()
    for _ in range(500):
        state = random_state(rng, 3, 3, spread=0.5)
        qdot = rng.normal(size=state.n_joints)
        s_avm, s_gvm = avm.scale(state, qdot, 0.01).scale, gvm.scale(state, qdot, 0.01).scale
        assert s_gvm <= s_avm + 1e-9
        assert s_gvm > s_avm - 0.05 - 1e-9 or s_gvm == 0.0


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(list(CASES)), st.floats(0.02, 1.0))
def test_gvm_output_satisfies_the_threshold_or_is_zero(seed, name, k):
    metric = CASES[name][0]()
    flt = GVMFilter(metric, k=k)
    rng = np.random.default_rng(seed)
    state = random_state(rng, 2, 3)
    qdot = rng.normal(size=state.n_joints)
    result = flt.scale(state, qdot, 0.01)
    assert 0.0 <= result.scale <= 1.0
    assert result.scale == 0.0 or metric.evaluate(state, result.qdot, 0.01) >= flt.threshold
    assert result.scale == 0.0 or np.isclose(
        (1.0 - result.scale) / k, round((1.0 - result.scale) / k), atol=1e-6)


def test_gvm_reports_the_binding_pair_and_validates():
    state, qdot = approach_state(np.random.default_rng(8))
    result = GVMFilter(SafetyIndex()).scale(state, qdot, 0.01)
    assert result.diagnostics["method"] == "GVM-SI"
    assert result.scale == 1.0 or result.diagnostics["binding_pair"] is not None
    with pytest.raises(ParameterError, match="k"):
        GVMFilter(SafetyIndex(), k=0.0)
    with pytest.raises(ParameterError, match="metric"):
        GVMFilter(object())


FUSED_METRICS = {
    "SI": SafetyIndex(), "SI-closest": SafetyIndex(points="closest"),
    "SI-axis": SafetyIndex(geometry="axis"),
    "SI-max-danger": SafetyIndex(SIParams(sample_selection="max_danger")),
}


def _fused_equals_the_scan(flt, state, qdot):
    """The compiled pass (``SafetyIndex.first_passing``) gives exactly the answer of
    ``GVMFilter._scan`` on the whole matrix of ``SafetyIndex.scaled``; returns the outcome."""
    state = with_geometry(state, flt.metric.geometry)
    fused = flt.metric.first_passing(state, qdot, flt.candidates, 0.01, flt.threshold)
    assert fused == flt._scan_pairs(state, qdot, 0.01)  # index, value, binding, clearance: ==
    index = fused[0]
    return "none" if index is None else "first" if index == 0 else "later"


@pytest.mark.skipif(not jit.ENABLED, reason="the fused scan is a compiled kernel")
@pytest.mark.parametrize("name", list(FUSED_METRICS))
@pytest.mark.parametrize("threshold, k", [(None, 0.05), (-0.5, 0.1)])
def test_the_fused_scan_equals_the_scan_of_the_whole_matrix(name, threshold, k):
    flt = GVMFilter(FUSED_METRICS[name], threshold, k=k)
    rng = np.random.default_rng(21)
    outcomes = set()
    for i in range(300):
        if i % 3 == 0:
            state, qdot = approach_state(rng)
        else:
            state = random_state(rng, int(rng.integers(0, 4)), int(rng.integers(0, 5)),
                                 spread=0.6)
            qdot = rng.normal(size=state.n_joints) * rng.choice([0.0, 0.5, 2.0])
        outcomes.add(_fused_equals_the_scan(flt, state, qdot))
    assert outcomes == {"none", "first", "later"}


@pytest.mark.skipif(not jit.ENABLED, reason="the fused scan is a compiled kernel")
@pytest.mark.parametrize("env_id, human", [("HRISafety/Setup1-v2", "stochastic"),
                                           ("HRISafety/TC4-v2", "scripted")])
def test_the_fused_scan_equals_the_scan_along_an_episode(env_id, human):
    """The states GVM-SI sees along an episode (the robot near and in the human)."""
    env = make_method("GVM-SI", gym.make(env_id, human=human, max_episode_seconds=6.0))
    seen = []
    scale = env.safety_filter.scale
    env.safety_filter.scale = lambda state, qdot, dt: seen.append((state, qdot)) or scale(
        state, qdot, dt)
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=1)
    for _ in range(300):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            break
    env.close()
    outcomes = set()
    for name, metric in FUSED_METRICS.items():
        flt = GVMFilter(metric)
        for state, qdot in seen if name == "SI" else seen[::4]:
            outcomes.add(_fused_equals_the_scan(flt, state, qdot))
    assert {"first", "later"} <= outcomes
