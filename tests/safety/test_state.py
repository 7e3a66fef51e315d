"""SafetyState: the checked constructor and the sensor models' ``measured`` one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.safety import AVMFilter, SafetyState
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


def test_measured_rejects_unknown_fields():
    with pytest.raises(TypeError, match="speed"):
        SafetyState.measured(**_copies(random_state(np.random.default_rng(3), 1, 1)), speed=1.0)
