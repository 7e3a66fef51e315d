"""The filter contract: a filter implements ``compute_scale``; an answer outside [0, 1], NaN, a
non-number or an exception is never trusted but stops the robot and is reported as a fault."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hri_safety_gym.safety import SafetyFilter, SafetyState
from hri_safety_gym.wrappers import SafetyFilterWrapper
from hri_safety_gym.wrappers.filter import FILTER_FIELDS
from tests.wrappers.stub import EchoEnv, point_state

TOWARD = np.array([0.2, 0.0, 0.0], dtype=np.float32)


class Answer(SafetyFilter):
    """Answers ``scale`` (or raises it, when it is an exception) on every step."""

    method = "answer"

    def __init__(self, scale: object) -> None:
        self.answer = scale

    def compute_scale(self, state: SafetyState, qdot: np.ndarray, dt: float
                      ) -> tuple[float, dict]:
        if isinstance(self.answer, Exception):
            raise self.answer
        return self.answer, {"binding_pair": None, "min_distance": 0.5}


def _step(safety_filter: SafetyFilter) -> tuple[SafetyFilterWrapper, dict]:
    wrapped = SafetyFilterWrapper(EchoEnv(distance=1.0), safety_filter, method="mine")
    wrapped.reset(seed=0)
    *_, info = wrapped.step(TOWARD)
    return wrapped, info


def test_a_good_answer_scales_the_command():
    wrapped, info = _step(Answer(0.5))
    np.testing.assert_allclose(info["received"], 0.5 * TOWARD)
    assert info["filter"]["method"] == "mine" and info["filter"]["scale"] == 0.5
    assert info["filter"]["fault"] == "" and wrapped.last_scale == 0.5
    assert all(isinstance(info["filter"][key], kind) for key, (kind, _) in FILTER_FIELDS.items())


@pytest.mark.parametrize("answer, reason", [
    (math.nan, "returned scale nan, outside [0, 1]"),
    (2.0, "returned scale 2.0, outside [0, 1]"),
    (-0.1, "returned scale -0.1, outside [0, 1]"),
    (None, "returned a scale of type NoneType, not a number in [0, 1]"),
    (ZeroDivisionError("division by zero"), "raised ZeroDivisionError: division by zero"),
])
def test_a_bad_answer_or_an_exception_stops_the_robot_and_is_reported(answer, reason):
    wrapped, info = _step(Answer(answer))
    np.testing.assert_array_equal(info["received"], 0.0)
    report = info["filter"]
    assert report["scale"] == 0.0 and report["intervened"] and wrapped.last_scale == 0.0
    assert isinstance(report["fault"], str) and report["fault"] == f"answer {reason}"
    assert report["min_distance"] == math.inf   # nothing of the untrusted answer is kept


def test_the_contract_holds_without_the_wrapper():
    state = point_state(1.0)
    result = Answer(math.inf).scale(state, np.ones(3), 0.02)
    assert result.scale == 0.0 and not np.any(result.qdot)
    assert result.diagnostics["fault"] == "answer returned scale inf, outside [0, 1]"
    assert Answer(1).scale(state, np.ones(3), 0.02).diagnostics["fault"] is None


def test_the_hook_is_abstract_and_the_wrapper_takes_filters_only():
    class NoHook(SafetyFilter):
        pass

    with pytest.raises(TypeError, match="compute_scale"):
        NoHook()
    with pytest.raises(TypeError, match="safety_filter must be a SafetyFilter"):
        SafetyFilterWrapper(EchoEnv(), lambda state, qdot, dt: 1.0, method="mine")
