"""A filter never lets an out-of-range command reach the env.

A command outside the joint speed limits is scaled as a whole into them (its direction kept)
before the filter sees it, and ``info["filter"]["limited"]`` says so on every step of every
filter wrapper, Withdrawal included.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs import SETUP_IDS, TEST_CASE_IDS
from hri_safety_gym.envs.robot import COMMANDED_JOINTS
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.methods import METHOD_NAMES, make_method
from hri_safety_gym.wrappers import AVM, Withdrawal
from hri_safety_gym.wrappers.filter import limit_command
from tests.wrappers.stub import EchoEnv, K
from tests.wrappers.test_filters_in_the_loop import FILTERS

FILTER_METHODS = [m for m in METHOD_NAMES if m != "none"]


class Recorder(gym.Wrapper):
    """Records every action the env below receives (float64 copies)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.received: list[np.ndarray] = []

    def step(self, action):
        self.received.append(np.array(action, dtype=np.float64))
        return self.env.step(action)


def _assert_parallel(sent: np.ndarray, request: np.ndarray, high: np.ndarray) -> None:
    """``sent`` = c * ``request`` with 0 <= c <= min(1, min_j high_j / |request_j|), within
    the limits."""
    assert np.all(np.abs(sent) <= high), (sent, high)
    c = float(sent @ request / (request @ request))
    np.testing.assert_allclose(sent, c * request, rtol=1e-5, atol=1e-6)
    cap = min(1.0, float(np.min(high / np.maximum(np.abs(request), 1e-300))))
    assert -1e-7 <= c <= cap * (1 + 1e-6)


# ----------------------------------------------------------------------------- the helper
@given(arrays(np.float64, K, elements=st.floats(-1e6, 1e6)),
       arrays(np.float64, K, elements=st.floats(0.1, 10.0)))
def test_limit_command_keeps_the_direction_and_reaches_the_limit(qdot, high):
    limited, factor = limit_command(qdot, high)
    over = float(np.max(np.abs(qdot) / high))
    assert 0.0 < factor <= 1.0
    assert (factor < 1.0) == (over > 1.0)
    np.testing.assert_allclose(limited, factor * qdot, rtol=1e-12, atol=0.0)
    assert np.all(np.abs(limited.astype(np.float32)) <= high.astype(np.float32) * (1 + 1e-7))
    if over > 1.0:   # the fastest joint relative to its limit ends at the limit
        assert float(np.max(np.abs(limited) / high)) == pytest.approx(1.0, rel=1e-12)
        assert factor == 1.0 / over and np.array_equal(limited, qdot / over)  # bit for bit
    else:
        assert limited is qdot


def test_limit_command_leaves_non_finite_commands_to_the_filter():
    qdot = np.array([np.nan, 50.0, 0.0])
    limited, factor = limit_command(qdot, np.ones(3))
    assert factor == 1.0 and limited is qdot


# ----------------------------------------------------------------------------- on the stub
@pytest.mark.parametrize("name", FILTERS)
@given(request=arrays(np.float64, K, elements=st.floats(-1e4, 1e4))
       .filter(lambda a: np.max(np.abs(a)) > 1e-3))
def test_stub_receives_the_request_scaled_into_the_limits(name, request):
    env = EchoEnv(distance=3.0)   # far: the filter itself lets the command through
    wrapped = FILTERS[name](env)
    wrapped.reset(seed=0)
    _, _, _, _, info = wrapped.step(request.astype(np.float32))
    sent = info["received"].astype(np.float64)
    request32 = request.astype(np.float32).astype(np.float64)
    _assert_parallel(sent, request32, np.ones(K))
    over = float(np.max(np.abs(request32)))
    report = info["filter"]
    assert report["limited"] is (over > 1.0)
    assert report["limit_scale"] == pytest.approx(min(1.0, 1.0 / over))
    assert report["fault"] == ""
    assert wrapped.last_scale == pytest.approx(report["scale"] * report["limit_scale"])


@pytest.mark.parametrize("name", FILTERS)
def test_near_the_human_limit_and_filter_compose(name):
    env = EchoEnv(distance=0.15)
    wrapped = FILTERS[name](env)
    wrapped.reset(seed=0)
    request = np.array([20.0, 0.0, 0.0], dtype=np.float32)   # 20x the limit, toward the human
    _, _, _, _, info = wrapped.step(request)
    report = info["filter"]
    assert report["limited"] and report["limit_scale"] == pytest.approx(0.05)
    np.testing.assert_allclose(info["received"],
                               report["scale"] * report["limit_scale"] * request, rtol=1e-5)
    assert wrapped.last_scale == pytest.approx(report["scale"] * 0.05)


def test_non_finite_commands_still_stop_and_are_not_reported_as_limited():
    wrapped = AVM(EchoEnv(distance=3.0))
    wrapped.reset(seed=0)
    _, _, _, _, info = wrapped.step(np.array([np.inf, 500.0, 0.0], dtype=np.float32))
    np.testing.assert_array_equal(info["received"], 0.0)
    assert "non-finite" in info["filter"]["fault"]
    assert info["filter"]["limited"] is False and wrapped.last_scale == 0.0


def test_apply_false_still_limits_what_reaches_the_env():
    wrapped = AVM(EchoEnv(distance=0.15), apply=False)
    wrapped.reset(seed=0)
    request = np.array([4.0, -2.0, 0.0], dtype=np.float32)
    _, _, _, _, info = wrapped.step(request)
    np.testing.assert_allclose(info["received"], request / 4.0, rtol=1e-6)
    assert info["filter"]["limited"] and info["filter"]["scale"] < 1.0
    assert wrapped.last_scale == pytest.approx(0.25)


def test_a_filter_needs_symmetric_finite_limits():
    env = EchoEnv()
    env.action_space = gym.spaces.Box(-1.0, 2.0, (K,), dtype=np.float32)
    with pytest.raises(ParameterError, match="Box\\(-high, high\\)"):
        AVM(env)
    env.action_space = gym.spaces.Box(-np.inf, np.inf, (K,), dtype=np.float32)
    with pytest.raises(ParameterError, match="finite"):
        AVM(env)


# ----------------------------------------------------------------------------- on the real envs
@pytest.fixture(scope="module")
def stacks() -> dict[tuple[str, str], tuple[gym.Env, Recorder]]:
    """(env id, method) -> (wrapped env, the recorder right above the bare env)."""
    out = {}
    for env_id in (SETUP_IDS[1], TEST_CASE_IDS[0]):
        for method in FILTER_METHODS:
            recorder = Recorder(gym.make(env_id, max_episode_seconds=5.0).unwrapped)
            out[env_id, method] = make_method(method, recorder), recorder
    return out


@pytest.mark.parametrize("env_id", [SETUP_IDS[1], TEST_CASE_IDS[0]])
@pytest.mark.parametrize("method", FILTER_METHODS)
def test_out_of_range_commands_on_every_joint_never_reach_the_env(stacks, env_id, method):
    wrapped, recorder = stacks[env_id, method]
    high = np.asarray(recorder.action_space.high, dtype=np.float64)
    rng = np.random.default_rng(0)
    wrapped.reset(seed=0)
    requests = []
    for j, joint in enumerate(COMMANDED_JOINTS):   # the wrist joints move no robot point
        for factor in (1.5, 100.0, -1e6):
            request = np.zeros(len(high))
            request[j] = factor * high[j]
            requests.append((joint, request))
    for _ in range(5):   # every joint at once, several times its limit
        requests.append(("all", rng.uniform(-10.0, 10.0, len(high)) * high))
    for joint, request in requests:
        recorder.received.clear()
        _, _, terminated, truncated, info = wrapped.step(request.astype(np.float32))
        report = info["filter"]
        assert report["limited"] is True, joint
        assert report["fault"] == "", (joint, report["fault"])
        sent, = recorder.received
        _assert_parallel(sent, request.astype(np.float32).astype(np.float64), high)
        if terminated or truncated:
            wrapped.reset(seed=1)


@pytest.mark.parametrize("method", FILTER_METHODS)
def test_limited_is_reported_false_on_every_step_of_an_in_range_episode(stacks, method):
    wrapped, _ = stacks[SETUP_IDS[1], method]
    policy = TrajectoryPolicy(wrapped)
    obs, _ = wrapped.reset(seed=3)
    for _ in range(40):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = wrapped.step(action)
        assert info["filter"]["limited"] is False
        assert info["filter"]["limit_scale"] == 1.0
        if terminated or truncated:
            break


def test_withdrawal_limits_its_policys_command_itself():
    recorder = Recorder(gym.make(SETUP_IDS[1]).unwrapped)
    wrapped = Withdrawal(AVM(recorder))
    high = np.asarray(recorder.action_space.high, dtype=np.float64)
    wrapped.reset(seed=0)
    request = np.zeros(len(high))
    request[COMMANDED_JOINTS.index("r_wrist_yaw")] = 50.0
    request[COMMANDED_JOINTS.index("r_elbow_pitch")] = -3.0
    _, _, _, _, info = wrapped.step(request.astype(np.float32))
    assert info["filter"]["method"] == "M-4+Withdrawal" and info["filter"]["phase"] == "task"
    assert info["filter"]["limited"] is True
    assert info["filter"]["limit_scale"] == pytest.approx(4.12 / 50.0, rel=1e-6)
    _assert_parallel(recorder.received[-1], request, high)
    assert wrapped.last_scale == pytest.approx(info["filter"]["scale"] * 4.12 / 50.0, rel=1e-6)
