"""SafetyState: the checked constructor and the sensor models' ``measured`` one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.safety import AVMFilter, MeasuredStates, SafetyState
from tests.reference.states import random_state


def _fields(state: SafetyState) -> dict:
    return {f.name: getattr(state, f.name) for f in dataclasses.fields(state)}


def _copies(state: SafetyState) -> dict:
    return {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in _fields(state).items()}


def test_measured_equals_the_checked_state_and_is_read_only():
    state = random_state(np.random.default_rng(1), 3, 4)
    measured = SafetyState.measured(**_copies(state))
    for name, value in _fields(state).items():
        np.testing.assert_array_equal(getattr(measured, name), value)
    assert measured.valid and not measured.human_segments.flags.writeable
    qdot = np.ones(state.n_joints)
    assert AVMFilter().scale(measured, qdot, 0.02).scale == AVMFilter().scale(state, qdot,
                                                                              0.02).scale


def test_a_non_finite_measurement_is_invalid_and_stops_the_filter():
    values = _copies(random_state(np.random.default_rng(2), 2, 3))
    values["human_velocities"][0, 1, 2] = np.nan
    measured = SafetyState.measured(**values)
    assert not measured.valid and "human_velocities" in measured.reason
    result = AVMFilter().scale(measured, np.ones(measured.n_joints), 0.02)
    assert result.scale == 0.0 and "human_velocities" in result.diagnostics["fault"]
    with pytest.raises(ParameterError, match="human_velocities"):
        SafetyState(**values)  # the checked constructor refuses it


ARRAY_FIELDS = ("robot_points", "robot_jacobians", "human_segments", "human_radii",
                "human_velocities", "robot_radii", "closest_robot_point", "closest_human_point",
                "closest_jacobian", "closest_normal")


@pytest.mark.parametrize("bad", [(), *((name,) for name in ARRAY_FIELDS),
                                 ("robot_points", "closest_normal"),
                                 ("human_segments", "human_radii", "closest_jacobian")])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_the_reason_names_exactly_the_non_finite_arrays(bad, value):
    """Each array field alone, and several at once, with one NaN or infinity in its last
    entry: the state is invalid and its reason names those fields, in field order, and no
    other; with none it is valid."""
    state = random_state(np.random.default_rng(4), 3, 4, closest_pair=True, robot_radii=True)
    values = _copies(state)
    assert all(values[name] is not None for name in ARRAY_FIELDS)
    for name in bad:
        values[name].reshape(-1)[-1] = value
    measured = SafetyState.measured(**values)
    assert measured.valid == (not bad)
    named = [name for name in ARRAY_FIELDS if name in bad]
    assert measured.reason == (f"non-finite measurement in {', '.join(named)}" if bad else "")


def test_measured_without_the_closest_pair_checks_the_rest():
    """The optional closest-pair arrays absent: the other arrays are still checked."""
    values = _copies(random_state(np.random.default_rng(5), 2, 3, closest_pair=True))
    for name in ("closest_robot_point", "closest_human_point", "closest_jacobian",
                 "closest_normal", "closest_distance"):
        values[name] = None
    assert SafetyState.measured(**values).valid
    values["robot_jacobians"] = values["robot_jacobians"].copy()  # measured made it read-only
    values["robot_jacobians"][0, 0, 0] = np.nan
    assert SafetyState.measured(**values).reason == "non-finite measurement in robot_jacobians"


def test_measured_rejects_unknown_fields():
    with pytest.raises(TypeError, match="speed"):
        SafetyState.measured(**_copies(random_state(np.random.default_rng(3), 1, 1)), speed=1.0)


def test_measured_states_keep_the_fixed_fields_and_check_each_measurement():
    """The env's builder: radii and labels given once (read-only), each call checked as
    ``SafetyState.measured``; a non-finite fixed radius makes every state invalid."""
    values = _copies(random_state(np.random.default_rng(6), 3, 4, closest_pair=True,
                                  robot_radii=True))
    fixed = {name: values.pop(name) for name in ("human_radii", "robot_radii",
                                                 "robot_point_names", "human_segment_names",
                                                 "human_regions")}
    states = MeasuredStates(**fixed)
    assert not fixed["human_radii"].flags.writeable
    first = states(**values)
    want = SafetyState.measured(**values, **fixed)
    for name, value in _fields(want).items():
        np.testing.assert_array_equal(getattr(first, name), value)
    moved = {**values, "robot_points": values["robot_points"] + 1.0}
    moved["closest_normal"] = np.array([np.nan, 0.0, 1.0])
    second = states(**moved)
    assert second.reason == "non-finite measurement in closest_normal" and first.valid
    np.testing.assert_array_equal(second.robot_points, moved["robot_points"])
    with pytest.raises(TypeError, match="human_radii"):
        states(**values, human_radii=fixed["human_radii"])
    bad = {**fixed, "human_radii": np.full(4, np.inf)}
    assert MeasuredStates(**bad)(**values).reason == "non-finite measurement in human_radii"
    with pytest.raises(TypeError, match="robot_points"):
        MeasuredStates(robot_points=values["robot_points"])
