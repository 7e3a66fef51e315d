"""GVM (Alg. 4) against the literal linear scan, for every shipped metric; pruning exactness."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hri_safety_gym.errors import ParameterError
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
    build_pairs,
    kernels,
)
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
    "PFL": (lambda: PowerForceMetric(), lambda: lg.hse_pfl(PFLParams()), 1000),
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


@pytest.mark.skipif(not kernels.ENABLED, reason="the early-exit scan is a compiled kernel")
def test_the_early_exit_scan_equals_the_scan_of_the_whole_matrix():
    metric = SafetyIndex()
    flt = GVMFilter(metric)
    rng = np.random.default_rng(21)
    outcomes = set()
    for i in range(300):
        if i % 2:
            state, qdot = approach_state(rng)
        else:
            state = random_state(rng, 3, 4, spread=0.6)
            qdot = rng.normal(size=state.n_joints) * 2.0
        pairs = build_pairs(state, metric.points)
        evaluator = metric.scaled(state, pairs, pairs.robot_velocities(qdot), flt.threshold)
        index, value, rejected = evaluator.first_passing(flt.candidates, flt.threshold)
        full = flt._scan(evaluator)
        assert (index, value) == full[:2], i
        if full[2] is None:
            assert rejected is None
        else:
            np.testing.assert_array_equal(rejected, full[2])
        outcomes.add("none" if index is None else "first" if index == 0 else "later")
    assert outcomes == {"none", "first", "later"}
