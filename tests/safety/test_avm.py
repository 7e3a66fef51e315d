"""AVM f (eq. 3.1-3.3), Alg. 1 (M-3, M-4, eq. 3.4), M-1, M-2 against their literal twins."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hri_safety_gym import jit
from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.safety import (
    AVMFilter,
    AVMParams,
    DistanceScalingFilter,
    StopInWorkspaceFilter,
    build_pairs,
    restriction,
)
from hri_safety_gym.safety.geometry import with_geometry
from tests.reference import literal_avm as la
from tests.reference.states import random_state

distances = st.floats(-0.1, 0.6)
angles = st.floats(0.0, math.pi)


def test_restriction_corners_of_fig_3_6():
    assert restriction(0.10, 0.0) == pytest.approx(0.0, abs=1e-12)
    assert restriction(0.10, math.pi) == pytest.approx(0.2)
    assert restriction(0.05, math.pi) == pytest.approx(0.2)
    for theta in np.linspace(0, math.pi, 7):
        assert restriction(0.30, theta) == pytest.approx(1.0)
        assert restriction(0.45, theta) == 1.0


def test_restriction_matches_literal_on_a_grid():
    d, theta = np.meshgrid(np.linspace(0.0, 0.4, 81), np.linspace(0.0, math.pi, 61))
    fast = restriction(d, theta)
    literal = np.vectorize(la.f)(d, theta)
    np.testing.assert_allclose(fast, literal, atol=1e-12)
    # Fig. 3.6 at d = 0.2 m: r = 0.55, r' = 0.05, so f = r -+ r' toward / away, sqrt(r^2 - r'^2)
    # sideways
    assert restriction(0.2, 0.0) == pytest.approx(0.50, abs=1e-12)
    assert restriction(0.2, math.pi) == pytest.approx(0.60, abs=1e-12)
    assert restriction(0.2, math.pi / 2) == pytest.approx(math.sqrt(0.3), abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(distances, angles, angles)
def test_restriction_in_unit_interval_and_asymmetric(d, t1, t2):
    f1, f2 = restriction(d, t1), restriction(d, t2)
    assert 0.0 <= f1 <= 1.0 + 1e-12
    if t1 <= t2:   # moving away (larger theta) is never restricted more
        assert f1 <= f2 + 1e-12


@settings(max_examples=200, deadline=None)
@given(distances, distances, angles)
def test_restriction_grows_with_distance(d1, d2, theta):
    if d1 <= d2:
        assert restriction(d1, theta) <= restriction(d2, theta) + 1e-12


def _filters():
    return {
        "M-4": (AVMFilter(), lambda s, q: la.avm(s, q)),
        "M-3": (AVMFilter(points="closest"), lambda s, q: la.avm(s, q, points="closest")),
        "M-4-hv": (AVMFilter(use_human_velocity=True),
                   lambda s, q: la.avm(s, q, use_human_velocity=True)),
        "M-3-hv": (AVMFilter(points="closest", use_human_velocity=True),
                   lambda s, q: la.avm(s, q, points="closest", use_human_velocity=True)),
        "M-1": (StopInWorkspaceFilter(), lambda s, q: la.m1(s, q)),
        "M-1-all": (StopInWorkspaceFilter(points="all"), lambda s, q: la.m1(s, q, points="all")),
        "M-2": (DistanceScalingFilter(), lambda s, q: la.m2(s, q)),
        "M-2-all": (DistanceScalingFilter(points="all"), lambda s, q: la.m2(s, q, points="all")),
    }


@pytest.mark.parametrize("name", list(_filters()))
def test_filters_match_literal_alg_1(name):
    flt, literal = _filters()[name]
    assert flt.scale.__self__.method_name == name.replace("-all", "")
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    for _ in range(1000):
        state = random_state(rng, int(rng.integers(1, 4)), int(rng.integers(1, 4)),
                             spread=0.5)
        qdot = rng.normal(size=state.n_joints) * rng.choice([0.0, 0.3, 3.0])
        result = flt.scale(state, qdot, 0.01)
        assert result.scale == pytest.approx(literal(state, qdot), abs=1e-9)
        np.testing.assert_allclose(result.qdot, result.scale * qdot)


def _axis_filters():
    return {
        "M-4": (AVMFilter(geometry="axis"), lambda s, q: la.avm(s, q, geometry="axis")),
        "M-3": (AVMFilter(points="closest", geometry="axis"),
                lambda s, q: la.avm(s, q, points="closest", geometry="axis")),
        "M-1": (StopInWorkspaceFilter(geometry="axis"),
                lambda s, q: la.m1(s, q, geometry="axis")),
        "M-2": (DistanceScalingFilter(points="all", geometry="axis"),
                lambda s, q: la.m2(s, q, points="all", geometry="axis")),
    }


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("name", list(_axis_filters()))
def test_axis_geometry_filters_match_literal(name, compiled, monkeypatch):
    """``geometry="axis"``: point to segment axis, the closest pair to the touched capsule's
    axis; compiled kernels and numpy paths both against the literal twin."""
    if compiled and not jit.ENABLED:
        pytest.skip("numba not available")
    monkeypatch.setattr(jit, "ENABLED", compiled)
    flt, literal = _axis_filters()[name]
    rng = np.random.default_rng(len(name) + 100)
    for _ in range(300):
        state = random_state(rng, int(rng.integers(1, 4)), int(rng.integers(1, 4)),
                             spread=0.5)
        qdot = rng.normal(size=state.n_joints) * rng.choice([0.0, 0.3, 3.0])
        assert flt.scale(state, qdot, 0.01).scale == pytest.approx(literal(state, qdot),
                                                                   abs=1e-9)


def test_axis_pairs_match_literal_and_exceed_the_surface_clearance():
    rng = np.random.default_rng(8)
    for _ in range(200):
        state = random_state(rng, int(rng.integers(1, 5)), int(rng.integers(1, 5)))
        for points in ("all", "closest"):
            axis = build_pairs(with_geometry(state, "axis"), points)
            literal = la.pairs(state, points, "axis")
            np.testing.assert_allclose(axis.clearance, [q["clearance"] for q in literal],
                                       atol=1e-9)
            surface = build_pairs(state, points)
            assert np.all(axis.clearance >= surface.clearance - 1e-9)
        assert with_geometry(state, "surface") is state


def test_pairs_match_literal_geometry():
    rng = np.random.default_rng(7)
    for _ in range(300):
        state = random_state(rng, int(rng.integers(1, 5)), int(rng.integers(1, 5)))
        for points in ("all", "closest"):
            pairs, literal = build_pairs(state, points), la.pairs(state, points)
            assert pairs.size == len(literal)
            np.testing.assert_allclose(pairs.clearance, [q["clearance"] for q in literal],
                                       atol=1e-9)
            np.testing.assert_allclose(pairs.displacement, [q["d"] for q in literal],
                                       atol=1e-9)
            np.testing.assert_allclose(pairs.human_velocity, [q["vh"] for q in literal],
                                       atol=1e-12)
            assert list(pairs.segment) == [q["seg"] for q in literal]
            assert list(pairs.robot_row) == [q["row"] for q in literal]


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["all", "closest"]), st.booleans())
def test_scaled_speeds_respect_every_pair_limit(seed, points, hv):
    rng = np.random.default_rng(seed)
    state = random_state(rng, 3, 3)
    qdot = rng.normal(size=state.n_joints)
    p = AVMParams()
    result = AVMFilter(p, points=points, use_human_velocity=hv).scale(state, qdot, 0.01)
    assert 0.0 <= result.scale <= 1.0
    for q in la.pairs(state, points):
        v = la.velocity(q["jac"], list(qdot))
        rel = la._sub(v, q["vh"]) if hv else v
        limit = la.f(q["clearance"], la.angle(q["d"], rel)) * p.v_safe
        assert result.scale * la._norm(v) <= limit + 1e-9


def test_avm_is_asymmetric_on_a_point_moving_toward_or_away():
    from hri_safety_gym.safety import SafetyState
    seg = np.array([[[0.2, -0.1, 0.0], [0.2, 0.1, 0.0]]])
    jac = np.eye(3)[None]
    state = SafetyState(np.zeros((1, 3)), jac, seg, np.array([0.0]), np.zeros((1, 2, 3)))
    toward = AVMFilter().scale(state, np.array([0.5, 0, 0]), 0.01)
    away = AVMFilter().scale(state, np.array([-0.5, 0, 0]), 0.01)
    assert toward.scale < away.scale < 1.0
    assert toward.diagnostics["binding_pair"] == (0, 0)
    still = AVMFilter().scale(state, np.zeros(3), 0.01)
    assert still.scale == 1.0 and still.diagnostics["binding_pair"] is None


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match="d_max"):
        AVMParams(d_min=0.3, d_max=0.2)
    with pytest.raises(ParameterError, match="f_rec"):
        AVMParams(f_rec=1.5)
    with pytest.raises(ParameterError, match="v_safe"):
        AVMParams(v_safe=0.0)
    with pytest.raises(UnknownNameError, match="all, closest"):
        AVMFilter(points="nearest")
