"""The Stable-Baselines3 adapter of the batched env gives what SB3's ``DummyVecEnv`` gives over
the same envs, and PPO trains on it."""

from __future__ import annotations

from functools import partial

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.vector import EnvRecipe

pytest.importorskip("stable_baselines3")
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from hri_safety_gym.vector.sb3 import SB3BatchedVecEnv
from hri_safety_gym.wrappers import SafetyMonitor
from tests.imports import imported_after

RECIPE = EnvRecipe("HRISafety/TC4-v3", {"max_episode_seconds": 0.3}, "M-4")
"""15-step episodes: the window below holds two episode ends per env."""


def test_the_adapter_steps_as_dummy_vec_env():
    ours = SB3BatchedVecEnv(RECIPE, 3, 2)
    theirs = DummyVecEnv([partial(RECIPE, i) for i in range(3)])
    try:
        assert ours.observation_space == theirs.observation_space
        assert ours.action_space == theirs.action_space
        ours.seed(4)
        theirs.seed(4)
        np.testing.assert_array_equal(ours.reset(), theirs.reset())
        rng = np.random.default_rng(0)
        high = ours.action_space.high
        ends = 0
        for _ in range(35):
            action = (rng.uniform(-0.5, 0.5, (3, 16)) * high).astype(np.float32)
            a, b = ours.step(action), theirs.step(action)
            for x, y in zip(a[:3], b[:3], strict=True):
                np.testing.assert_array_equal(x, y)
            for mine, ref in zip(a[3], b[3], strict=True):
                for key in ("cost", "time", "reward_action", "TimeLimit.truncated"):
                    assert mine.get(key) == ref.get(key), key
                np.testing.assert_array_equal(mine["safety"], ref["safety"])
                assert mine["filter"]["scale"] == ref["filter"]["scale"]
                if "terminal_observation" in ref:
                    ends += 1
                    np.testing.assert_array_equal(mine["terminal_observation"],
                                                  ref["terminal_observation"])
                else:
                    assert "terminal_observation" not in mine
        assert ends == 6
        assert ours.get_attr("control_dt", [1]) == [0.02]
        assert ours.env_method("get_wrapper_attr", "max_episode_seconds") == [0.3] * 3
        for wrapper in (SafetyMonitor, TimeLimit, Monitor):
            assert ours.env_is_wrapped(wrapper) == theirs.env_is_wrapped(wrapper), wrapper
        assert ours.env_is_wrapped(TimeLimit, [1, 2]) == [True, True]
        assert ours.env_is_wrapped(Monitor) == [False] * 3
    finally:
        ours.close()
        theirs.close()


@pytest.mark.slow
def test_ppo_learns_on_the_adapter():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    envs = VecMonitor(SB3BatchedVecEnv(RECIPE, 4, 2))
    try:
        model = PPO("MlpPolicy", envs, n_steps=32, batch_size=64, n_epochs=1, seed=0,
                    device="cpu")
        model.learn(256)
        assert model.num_timesteps == 256 and len(model.ep_info_buffer) > 0
    finally:
        envs.close()


def test_the_core_does_not_import_sb3():
    assert imported_after("import hri_safety_gym.vector", ("stable_baselines3", "torch")) == []
    assert gym.__version__     # gymnasium itself is a core dependency
