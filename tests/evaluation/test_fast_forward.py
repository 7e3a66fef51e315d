"""The periodic-stall fast-forward: its metrics equal those of the episode stepped to its end."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.evaluation.controllers import CallableController
from hri_safety_gym.evaluation.fast_forward import LimitCycleDetector
from hri_safety_gym.evaluation.runner import ROW_FIELDS, EpisodeTask, run_episode
from hri_safety_gym.methods import make_method
from hri_safety_gym.wrappers import SafetyMonitor, SensorNoise

METRICS = [k for k in ROW_FIELDS if k not in ("wall_time_s", "fast_forward_s")]


def _rows(env_id: str, method: str, seconds: float) -> tuple[dict, dict]:
    kwargs = {"max_episode_seconds": seconds}
    fast = run_episode(EpisodeTask(env_id, method, 0, 0, env_kwargs=kwargs))
    full = run_episode(EpisodeTask(env_id, method, 0, 0, fast_forward=False, env_kwargs=kwargs))
    assert fast["status"] == full["status"] == "ok", (fast["error"], full["error"])
    return fast, full


def _assert_same_metrics(fast: dict, full: dict) -> None:
    for key in METRICS:
        if isinstance(full[key], float):
            assert fast[key] == pytest.approx(full[key], rel=1e-9, abs=1e-9), key
        else:
            assert fast[key] == full[key], key


@pytest.mark.parametrize(("env_id", "method", "seconds"), [
    ("HRISafety/Setup1-v1", "M-1", 60.0),     # blocked after 3 placements
    ("HRISafety/Setup6-v1", "M-2", 40.0),     # blocked at Setup 6's rest pose
])
def test_fast_forward_gives_the_metrics_of_the_full_episode(env_id, method, seconds):
    fast, full = _rows(env_id, method, seconds)
    assert fast["truncated"] is True
    assert fast["fast_forward_s"] > 10.0
    assert full["fast_forward_s"] == 0.0
    _assert_same_metrics(fast, full)


def test_an_episode_that_progresses_is_never_fast_forwarded():
    fast, full = _rows("HRISafety/Setup1-v1", "M-4", 400.0)
    assert fast["fast_forward_s"] == 0.0 and fast["truncated"] is False
    _assert_same_metrics(fast, full)


def _detector(env: gym.Env, controller=None) -> LimitCycleDetector:
    env = SafetyMonitor(env)
    return LimitCycleDetector(env, controller or TrajectoryPolicy(env))


def test_detection_needs_a_repeating_human_and_known_loop_states():
    assert _detector(make_method("M-1", gym.make("HRISafety/Setup1-v1"))).steps == 200  # 4 s
    stochastic = _detector(gym.make("HRISafety/Setup1-v1", human="stochastic"))
    assert not stochastic.enabled and "does not repeat" in stochastic.reason
    noisy = _detector(SensorNoise(gym.make("HRISafety/Setup1-v1")))
    assert not noisy.enabled and "wrapper" in noisy.reason
    custom = _detector(gym.make("HRISafety/Setup1-v1"), CallableController(np.zeros_like))
    assert not custom.enabled and "controller" in custom.reason
    assert _detector(gym.make("HRISafety/TC1-v1")).enabled  # a held pose repeats
    hand_motion = _detector(gym.make("HRISafety/TC5-v1"))  # the hand moves once
    assert not hand_motion.enabled and "does not repeat" in hand_motion.reason


def test_it_takes_one_period_of_history_and_two_matching_periods():
    env = SafetyMonitor(gym.make("HRISafety/TC1-v1", max_episode_seconds=30.0))
    detector = LimitCycleDetector(env, TrajectoryPolicy(env), cycles=2)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
    fired = []
    for _ in range(5 * detector.steps):
        env.step(zero)
        fired.append(detector.observe())
    # a robot held still next to a held pose is periodic, but only found so after 3 periods
    first = fired.index(True)
    assert 3 * detector.steps - 1 <= first < 5 * detector.steps


def test_extend_periodic_rejects_a_period_longer_than_the_records():
    env = SafetyMonitor(gym.make("HRISafety/Setup1-v1"))
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, dtype=env.action_space.dtype))
    with pytest.raises(ValueError, match="period_steps"):
        env.extend_periodic(2)
