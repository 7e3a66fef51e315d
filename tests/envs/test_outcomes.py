"""The dissertation's safety outcomes on the test cases (sections 3.4.1, 4.3.2, 4.3.3).

What does not reproduce is marked ``xfail(strict=True)``: it fails the suite the day it starts to
pass, so the README's statement about it cannot go stale.
"""

from __future__ import annotations

from functools import cache

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy, make_method
from hri_safety_gym.envs import TEST_CASE_IDS
from hri_safety_gym.perception import nearest_human_point
from hri_safety_gym.safety import SafetyIndex
from hri_safety_gym.wrappers import AVM, GVM, SafetyMonitor, read_safety_state


@cache
def profile(env_id: str, method: str) -> dict[str, np.ndarray | dict]:
    """One episode: per-step time (s), end-effector speed (m/s), end-effector clearance to the
    human (m) and scaler, and the episode metrics."""
    env = SafetyMonitor(make_method(method, gym.make(env_id)))
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    rows, done = [], False
    while not done:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        state = read_safety_state(env)
        clearance, _ = nearest_human_point(state, state.robot_point_names.index("r_ee"))
        rows.append((info["time"], info["hri"]["ee_speed"], clearance,
                     info.get("filter", {}).get("scale", 1.0)))
        done = terminated or truncated
    time, speed, clearance, scale = np.array(rows).T
    return {"time": time, "speed": speed, "clearance": clearance, "scale": scale,
            "episode": info["episode"]}


@pytest.mark.parametrize("env_id", TEST_CASE_IDS)
def test_without_a_method_every_case_hits_the_human_while_moving(env_id):
    assert profile(env_id, "none")["episode"]["contacts_robot_caused"] > 0


@pytest.mark.parametrize("method", ["M-4", "GVM-SI"])
@pytest.mark.parametrize("env_id", TEST_CASE_IDS)
def test_m4_and_gvm_si_prevent_every_contact_while_moving(env_id, method):
    assert profile(env_id, method)["episode"]["contacts_robot_caused"] == 0


@pytest.mark.parametrize("env_id", TEST_CASE_IDS[:4])
def test_m3_comes_faster_and_closer_than_m4(env_id):
    """Fig. 3.21-3.24: M-3 underestimates the danger (closest pair only). TC-1 v1 started
    0.086 m from the human, inside D_min, where neither moved (eq. 3.2 gives f = 0 there); v2
    starts outside D_min (issue 15)."""
    m3, m4 = profile(env_id, "M-3"), profile(env_id, "M-4")
    assert m3["speed"].max() > m4["speed"].max()
    assert m3["clearance"].min() <= m4["clearance"].min() + 1e-3


@pytest.mark.parametrize("env_id", TEST_CASE_IDS[4:])
def test_gvm_si_restricts_before_avm(env_id):
    """Fig. 4.11-4.12: the Safety Index anticipates the human."""
    def first(method):
        p = profile(env_id, method)
        return p["time"][np.argmax(p["scale"] < 1.0)]

    assert first("GVM-SI") < first("M-4")


def _scales_along_the_asymmetry_path(make_filter) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scalers computed but not applied on the asymmetry motion: (clearance, scale, approaching)."""
    env = make_filter(gym.make(TEST_CASE_IDS[4], variant="asymmetry"))
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    rows, done = [], False
    while not done:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        state = read_safety_state(env)
        clearance, _ = nearest_human_point(state, state.robot_point_names.index("r_ee"))
        rows.append((clearance, info["filter"]["scale"], env.unwrapped.task.progress < 0.5,
                     info["hri"]["ee_speed"]))
        done = terminated or truncated
    clearance, scale, approaching, speed = np.array(rows).T
    moving = speed > 0.05
    return clearance[moving], scale[moving], approaching[moving].astype(bool)


def _approach_minus_away(make_filter) -> list[float]:
    clearance, scale, approaching = _scales_along_the_asymmetry_path(make_filter)
    differences = []
    for d in (0.20, 0.15, 0.12):
        toward = scale[approaching][np.argmin(np.abs(clearance[approaching] - d))]
        away = scale[~approaching][np.argmin(np.abs(clearance[~approaching] - d))]
        differences.append(away - toward)
    return differences


def test_avm_restricts_approaching_more_than_moving_away():
    assert all(diff > 0.0 for diff in _approach_minus_away(lambda e: AVM(e, apply=False)))


@pytest.mark.xfail(strict=True, reason="does not reproduce with the calibrated DS and "
                   "A_h = 2 m/s^2: GVM-SI computes s = 0 on the whole asymmetry path (SI is "
                   "about -0.97 at 0.33 m from a motionless hand with the robot still)")
def test_gvm_si_restricts_approaching_more_than_moving_away():
    differences = _approach_minus_away(lambda e: GVM(e, SafetyIndex(), apply=False))
    assert all(diff > 0.0 for diff in differences)
