"""Penetrating states: every filter refuses a command that drives the deepest point further into
the human, and AVM lets a withdrawing command move at most F_rec V_safe.

The states are generated so that the grid geometry and the signed closest pair agree (as MuJoCo
reports them): a robot sphere of radius r_r at point p penetrates a human capsule of radius r_h
by depth -d; the normal n points from p to its closest axis point, the robot's witness point is
p + r_r n and the human's p + (r_r + d) n (the witness points swap sides: human - robot = d n).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hri_safety_gym.safety import (
    AVMFilter,
    AVMMetric,
    AVMParams,
    DistanceScalingFilter,
    GVMFilter,
    PowerForceMetric,
    SafetyIndex,
    SafetyState,
    SeparationMonitoringMetric,
    StopInWorkspaceFilter,
)
from hri_safety_gym.safety.perception import depth_view
from tests.reference.states import unit_vector

V_SAFE, F_REC = AVMParams().v_safe, AVMParams().f_rec

FILTERS = {
    "M-1": lambda: StopInWorkspaceFilter(AVMParams(), points="closest"),
    "M-2": lambda: DistanceScalingFilter(AVMParams(), points="closest"),
    "M-3": lambda: AVMFilter(points="closest"),
    "M-4": lambda: AVMFilter(),
    "M-3-hv": lambda: AVMFilter(points="closest", use_human_velocity=True),
    "M-4-hv": lambda: AVMFilter(use_human_velocity=True),
    "GVM-SI": lambda: GVMFilter(SafetyIndex(), -0.8),
    "GVM-AVM": lambda: GVMFilter(AVMMetric()),
    "GVM-SSM": lambda: GVMFilter(SeparationMonitoringMetric()),
    "GVM-PFL": lambda: GVMFilter(PowerForceMetric()),
}
"""Every filter. ISO/TS 15066's power and force limiting (GVM-PFL) permits a contact's onset
below the region's permissible speed, but never a push into a human the robot touches."""
AVM_FILTERS = ("M-3", "M-4", "M-3-hv", "M-4-hv")
"""The filters whose definition lets a point inside D_min move away (eq. 3.1: f(D_min, pi) =
F_rec); M-1 and M-2 stop inside D_max / D_min whatever the direction, and the Safety Index scores
a collision ds_max whatever the motion (eq. 4.1, case (i))."""


def penetrating_state(rng: np.random.Generator, depth: float, human_speed: float,
                      ) -> tuple[SafetyState, np.ndarray]:
    """A state whose robot point 0 penetrates capsule 0 by ``depth`` (m) and its 3x3 Jacobian
    (invertible), with 3 more robot points and 2 more capsules well beyond D_max. Returns
    (state, normal)."""
    r_h, r_r = rng.uniform(0.03, 0.08), rng.uniform(0.02, 0.05)
    depth = min(depth, r_h + r_r - 0.012)              # the point stays in front of the axis
    axis = unit_vector(rng)
    normal = unit_vector(rng)
    normal -= (normal @ axis) * axis
    normal /= np.linalg.norm(normal)
    centre = rng.uniform(-0.3, 0.3, 3)
    half = rng.uniform(0.05, 0.15)
    p = centre - (r_h + r_r - depth) * normal           # |axis point - p| - r_h - r_r = -depth
    far = [centre + 1.0 + 0.2 * i for i in range(3)]
    points = np.array([p, *far])
    jac = np.stack([np.eye(3) + rng.normal(scale=0.2, size=(3, 3)) for _ in points])
    segments = np.array([[centre - half * axis, centre + half * axis],
                         [centre - 2.0, centre - 2.2], [centre + 3.0, centre + 3.1]])
    velocities = rng.normal(size=(3, 2, 3)) * human_speed / np.sqrt(3)
    robot_witness = p + r_r * normal
    state = SafetyState(
        robot_points=points, robot_jacobians=jac, human_segments=segments,
        human_radii=np.array([r_h, 0.05, 0.05]), human_velocities=velocities,
        robot_radii=np.array([r_r, 0.03, 0.03, 0.03]), closest_robot_point=robot_witness,
        closest_human_point=robot_witness - depth * normal, closest_jacobian=jac[0],
        closest_distance=-depth, closest_normal=normal,
        human_regions=("lower_arm", "chest", "abdomen"))
    return state, normal


def _normal_speed(state: SafetyState, normal: np.ndarray, qdot: np.ndarray) -> float:
    """Speed (m/s) of the deepest robot point along the normal, into the human positive."""
    return float(normal @ state.closest_jacobian @ qdot)


@pytest.mark.parametrize("sensor", ["suit", "depth"])
@pytest.mark.parametrize("name", list(FILTERS))
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), depth=st.floats(0.0005, 0.06),
       speed=st.floats(0.02, 1.0), human_speed=st.floats(0.0, 2.0))
def test_no_filter_pushes_further_into_the_human(name, sensor, seed, depth, speed, human_speed):
    rng = np.random.default_rng(seed)
    state, normal = penetrating_state(rng, depth, human_speed)
    state = depth_view(state) if sensor == "depth" else state
    qdot = np.linalg.solve(state.closest_jacobian, speed * normal)   # straight into the human
    result = FILTERS[name]().scale(state, qdot, 0.02)
    if name.endswith("-hv"):
        # eq. 3.4 judges the motion relative to the human: a push is allowed only while the
        # human recedes faster, so the contact point still moves out of the human relative to it
        human = state.human_velocities[0].mean(axis=0)     # capsule 0's centre (depth: its point)
        relative = state.closest_jacobian @ result.qdot - human
        assert result.scale == 0.0 or relative @ normal < 0.0
        return
    assert result.scale == 0.0
    assert _normal_speed(state, normal, result.qdot) == 0.0


@pytest.mark.parametrize("sensor", ["suit", "depth"])
@pytest.mark.parametrize("name", AVM_FILTERS)
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), depth=st.floats(0.0005, 0.06),
       speed=st.floats(0.02, 1.0))
def test_avm_lets_a_withdrawing_command_move_at_most_f_rec_v_safe(name, sensor, seed, depth,
                                                                  speed):
    rng = np.random.default_rng(seed)
    state, normal = penetrating_state(rng, depth, human_speed=0.0)   # eq. 3.4 needs V_h <= V_j
    state = depth_view(state) if sensor == "depth" else state
    qdot = np.linalg.solve(state.closest_jacobian, -speed * normal)  # straight out
    result = FILTERS[name]().scale(state, qdot, 0.02)
    assert result.scale > 0.0
    moved = state.closest_jacobian @ result.qdot
    assert np.linalg.norm(moved) <= F_REC * V_SAFE * (1 + 1e-9)
    assert _normal_speed(state, normal, result.qdot) < 0.0


@pytest.mark.parametrize("sensor", ["suit", "depth"])
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), depth=st.floats(0.0005, 0.06),
       speed=st.floats(0.02, 3.0), human_speed=st.floats(0.0, 2.0))
def test_power_force_limiting_lets_a_withdrawal_move_at_full_speed(sensor, seed, depth, speed,
                                                                   human_speed):
    """Straight out of the human nothing is pushed in: no pair limits the command (the other
    robot points are beyond the reach of a contact)."""
    rng = np.random.default_rng(seed)
    state, normal = penetrating_state(rng, depth, human_speed)
    state = depth_view(state) if sensor == "depth" else state
    qdot = np.linalg.solve(state.closest_jacobian, -speed * normal)
    result = FILTERS["GVM-PFL"]().scale(state, qdot, 0.02)
    assert result.scale == 1.0


@pytest.mark.parametrize("name", ["M-1", "M-2", "GVM-SI"])
def test_distance_only_methods_stop_in_penetration_whatever_the_direction(name):
    rng = np.random.default_rng(3)
    state, normal = penetrating_state(rng, 0.01, human_speed=0.0)
    qdot = np.linalg.solve(state.closest_jacobian, -0.2 * normal)
    assert FILTERS[name]().scale(state, qdot, 0.02).scale == 0.0


def test_witness_points_point_the_wrong_way_and_are_not_used():
    """The witness points' difference is -|d| n in penetration; the filters use the normal."""
    rng = np.random.default_rng(0)
    state, normal = penetrating_state(rng, 0.02, human_speed=0.0)
    gap = state.closest_human_point - state.closest_robot_point
    assert gap @ normal == pytest.approx(-0.02)
    # a state whose normal is flipped (as if taken from the witness points) lets the push through
    flipped = SafetyState(**{**{f: getattr(state, f) for f in (
        "robot_points", "robot_jacobians", "human_segments", "human_radii", "human_velocities",
        "robot_radii", "closest_robot_point", "closest_human_point", "closest_jacobian",
        "closest_distance")}, "closest_normal": -normal})
    qdot = np.linalg.solve(state.closest_jacobian, 0.2 * normal)
    assert AVMFilter(points="closest").scale(flipped, qdot, 0.02).scale > 0.0
    assert AVMFilter(points="closest").scale(state, qdot, 0.02).scale == 0.0


@pytest.mark.parametrize("change, match", [({"closest_normal": None}, "closest_normal"),
                                            ({"closest_distance": None}, "closest_distance"),
                                            ({"closest_normal": "double"}, "unit vector")])
def test_a_closest_pair_without_a_true_normal_is_refused(change, match):
    rng = np.random.default_rng(0)
    state, normal = penetrating_state(rng, 0.02, human_speed=0.0)
    fields = {f: getattr(state, f) for f in (
        "robot_points", "robot_jacobians", "human_segments", "human_radii", "human_velocities",
        "closest_robot_point", "closest_human_point", "closest_jacobian", "closest_distance",
        "closest_normal")}
    fields.update({k: 2 * normal if v == "double" else v for k, v in change.items()})
    with pytest.raises(Exception, match=match):
        SafetyState(**fields)
