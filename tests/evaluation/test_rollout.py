"""The shared episode loop: every step once, the last one ends the episode, early stops."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from hri_safety_gym.envs import TEST_CASE_IDS
from hri_safety_gym.evaluation.rollout import rollout, steps


def test_steps_run_to_the_end_and_stop_there():
    env = gym.make(TEST_CASE_IDS[1], max_episode_seconds=0.5)
    run = list(steps(env, seed=0))
    assert len(run) == 25
    assert run[-1].truncated and not any(s.terminated or s.truncated for s in run[:-1])
    np.testing.assert_allclose([s.info["time"] for s in run], 0.02 * np.arange(1, 26))


def test_a_callable_controller_and_max_steps():
    env = gym.make(TEST_CASE_IDS[1])
    seen = []

    def still(obs):
        seen.append(obs)
        return np.zeros(env.action_space.shape)
    infos = rollout(env, still, seed=0, max_steps=7)
    assert len(infos) == len(seen) == 7
    assert all(i["hri"]["ee_speed"] < 1e-3 for i in infos)


def test_same_seed_same_rollout():
    a = rollout(gym.make(TEST_CASE_IDS[3], max_episode_seconds=0.4), seed=2)
    b = rollout(gym.make(TEST_CASE_IDS[3], max_episode_seconds=0.4), seed=2)
    assert [i["hri"]["min_distance"] for i in a] == [i["hri"]["min_distance"] for i in b]
