"""What each filter lets through, on a recording stub env and on the real envs."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.evaluation.rollout import rollout
from hri_safety_gym.methods import METHOD_NAMES, make_method
from hri_safety_gym.safety import SafetyIndex
from hri_safety_gym.wrappers import (
    AVM,
    GVM,
    DepthSensor,
    DistanceScaling,
    SafetyMonitor,
    SensorDropout,
    SensorLatency,
    SensorNoise,
    StopInWorkspace,
    Withdrawal,
)
from tests.wrappers.stub import EchoEnv

TOWARD = np.array([0.2, 0.0, 0.0])   # 0.2 m/s toward the human (on +x)
AWAY = -TOWARD
FILTERS = {
    "M-1": StopInWorkspace, "M-2": DistanceScaling, "M-3": lambda e: AVM(e, points="closest"),
    "M-4": AVM, "GVM-SI": lambda e: GVM(e, SafetyIndex(), method="GVM-SI"),
}


def _sent(wrapped: gym.Env, command: np.ndarray) -> tuple[np.ndarray, dict]:
    wrapped.reset(seed=0)
    _, _, _, _, info = wrapped.step(command.astype(np.float32))
    return info["received"], info["filter"]


@pytest.mark.parametrize("name", FILTERS)
def test_far_from_the_human_the_command_passes_unchanged(name):
    received, report = _sent(FILTERS[name](EchoEnv(distance=3.0)), TOWARD)
    np.testing.assert_allclose(received, TOWARD, rtol=1e-6)
    assert report["scale"] == 1.0 and not report["intervened"] and report["fault"] == ""


@pytest.mark.parametrize("name", FILTERS)
def test_near_the_human_the_command_is_scaled(name):
    received, report = _sent(FILTERS[name](EchoEnv(distance=0.15)), TOWARD)
    assert report["intervened"] and 0.0 <= report["scale"] < 1.0
    np.testing.assert_allclose(received, report["scale"] * TOWARD, rtol=1e-5, atol=1e-7)


def test_avm_is_asymmetric_in_the_loop():
    _, toward = _sent(AVM(EchoEnv(distance=0.15)), TOWARD)
    _, away = _sent(AVM(EchoEnv(distance=0.15)), AWAY)
    assert away["scale"] > toward["scale"]


@pytest.mark.parametrize("name", FILTERS)
def test_faults_stop_the_robot_and_say_why(name):
    env = EchoEnv(distance=3.0)
    wrapped = FILTERS[name](env)
    wrapped.reset(seed=0)
    _, _, _, _, info = wrapped.step(np.array([np.nan, 0, 0], dtype=np.float32))
    np.testing.assert_array_equal(info["received"], 0.0)
    assert "non-finite" in info["filter"]["fault"]
    env.valid = False
    _, _, _, _, info = wrapped.step(TOWARD.astype(np.float32))
    np.testing.assert_array_equal(info["received"], 0.0)
    assert "invalid" in info["filter"]["fault"]
    assert wrapped.last_scale == 0.0


def test_a_stale_state_stops_the_robot():
    wrapped = AVM(SensorLatency(EchoEnv(distance=3.0), delay=0.2), max_state_age=0.1)
    wrapped.reset(seed=0)
    for _ in range(20):
        _, _, _, _, info = wrapped.step(TOWARD.astype(np.float32))
    assert "stale" in info["filter"]["fault"]
    np.testing.assert_array_equal(info["received"], 0.0)


def test_latency_below_the_age_limit_passes_with_the_old_state():
    env = EchoEnv(distance=3.0)
    sensor = SensorLatency(env, delay=0.06)
    wrapped = AVM(sensor, max_state_age=0.1)
    wrapped.reset(seed=0)
    for _ in range(10):
        _, _, _, _, info = wrapped.step(TOWARD.astype(np.float32))
    assert info["filter"]["fault"] == ""
    assert env.time - sensor.safety_state().timestamp == pytest.approx(0.06)


def test_dropout_invalid_mode_stops_and_hold_mode_ages():
    wrapped = AVM(SensorDropout(EchoEnv(distance=3.0), rate=1.0, mode="invalid"))
    wrapped.reset(seed=0)
    wrapped.step(TOWARD.astype(np.float32))
    _, _, _, _, info = wrapped.step(TOWARD.astype(np.float32))
    assert "sensor dropout" in info["filter"]["fault"]
    hold = AVM(SensorDropout(EchoEnv(distance=3.0), rate=1.0, mode="hold"), max_state_age=0.1)
    hold.reset(seed=0)
    faults = [hold.step(TOWARD.astype(np.float32))[4]["filter"]["fault"] for _ in range(10)]
    assert faults[0] == "" and "stale" in faults[-1]


def test_noise_is_seeded_and_shared_within_a_step():
    def measured(seed):
        sensor = SensorNoise(EchoEnv(distance=0.5), position_std=0.01)
        sensor.reset(seed=seed)
        first, again = sensor.safety_state(), sensor.safety_state()
        np.testing.assert_array_equal(first.human_segments, again.human_segments)
        return first.human_segments

    np.testing.assert_array_equal(measured(3), measured(3))
    assert not np.array_equal(measured(3), measured(4))


def test_depth_sensor_keeps_one_point():
    env = gym.make("HRISafety/TC1-v1")
    env.reset(seed=0)
    state = DepthSensor(env).safety_state()
    assert state.human_segments.shape == (1, 2, 3)


@pytest.mark.parametrize("kwargs, match", [
    ({"points": "some"}, "points"), ({"d_min": -1.0}, "d_min"), ({"f_rec": 2.0}, "f_rec"),
    ({"max_state_age": 0.0}, "max_state_age")])
def test_bad_parameters_name_the_argument(kwargs, match):
    with pytest.raises((ParameterError, UnknownNameError), match=match):
        AVM(EchoEnv(), **kwargs)


def test_sensor_parameters_are_validated():
    with pytest.raises(ParameterError, match="delay"):
        SensorLatency(EchoEnv(), delay=-1)
    with pytest.raises(ParameterError, match="rate"):
        SensorDropout(EchoEnv(), rate=1.5)
    with pytest.raises(UnknownNameError, match="dropout mode"):
        SensorDropout(EchoEnv(), mode="lose")
    with pytest.raises(ParameterError, match="position_std"):
        SensorNoise(EchoEnv(), position_std=-0.1)


def test_withdrawal_needs_an_audit_below():
    with pytest.raises(TypeError, match="audit"):
        Withdrawal(EchoEnv())


def test_unknown_method_lists_the_valid_ones():
    with pytest.raises(UnknownNameError, match="M-4"):
        make_method("M-5", EchoEnv())


def test_wrappers_record_their_arguments():
    wrapped = AVM(EchoEnv(), points="closest", d_max=0.4)
    assert wrapped._saved_kwargs["points"] == "closest"
    assert wrapped._saved_kwargs["d_max"] == 0.4


def test_the_scripted_policy_advances_by_the_applied_scale():
    env = AVM(gym.make("HRISafety/TC2-v1"))
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    scales = []
    for _ in range(120):
        action, _ = policy.predict(obs)
        obs, _, _, _, info = env.step(action)
        scales.append(info["filter"]["scale"])
    # the internal time is the sum of the applied scalers (the first call does not advance)
    assert policy.internal_time == pytest.approx(sum(scales[:-1]) * 0.02, abs=0.02 * 6)
    assert min(scales) < 1.0


@pytest.mark.parametrize("name", METHOD_NAMES)
def test_every_method_stacks_with_the_monitor(name):
    env = SafetyMonitor(make_method(name, gym.make("HRISafety/Setup1-v1",
                                                     max_episode_seconds=1.0)))
    info = rollout(env, seed=0)[-1]
    episode = info["hri_episode"]
    assert episode["truncated"] and episode["completion_time_s"] == pytest.approx(1.0)
    assert {"contacts_robot_caused", "peak_contact_force_n", "iso_limit_exceeded",
            "time_too_close_s", "time_close_s", "mean_scale", "time_stopped_s",
            "binding_pair", "placements_done"} <= set(episode)
    if name != "none":
        assert info["filter"]["method"] == name


@pytest.mark.parametrize("name", ["M-2", "M-3", "M-4"])
def test_the_binding_limit_and_speed_give_the_scaler(name):
    """Where a pair's speed limit set the scaler, ``scale * binding_speed = binding_limit``
    (the robot point that binds moves exactly at its limit); where none did, the stand-ins."""
    env = make_method(name, gym.make("HRISafety/Setup1-v3", human="scripted"))
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    bound = 0
    for _ in range(1500):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        report = info["filter"]
        limit, speed, scale = report["binding_limit"], report["binding_speed"], report["scale"]
        if report["binding_pair"] and 0.0 < scale < 1.0 and math.isfinite(limit):
            bound += 1
            assert scale * speed == pytest.approx(limit, rel=1e-9)
        if terminated or truncated:
            break
    env.close()
    assert bound > 20
