"""The converters between Gymnasium's step and Safety-Gymnasium's 6-tuple."""

import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.wrappers import Gymnasium2SafetyGymnasium, SafetyGymnasium2Gymnasium
from tests.imports import imported_after

ENV = "HRISafety/TC1-v3"


class NoCost(gym.Env):
    """One-step episodes without ``info["cost"]``."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (1,))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action):
        return np.zeros(1, dtype=np.float32), 0.0, True, False, {}


def test_the_6_tuple_wrapper_runs_a_whole_episode():
    env = Gymnasium2SafetyGymnasium(gym.make(ENV))
    env.reset(seed=0)
    n = 0
    while True:
        result = env.step(env.action_space.sample())
        assert len(result) == 6
        _, _, cost, terminated, truncated, info = result
        assert isinstance(cost, float) and cost == info["cost"]
        n += 1
        if terminated or truncated:
            break
    assert n == 400        # TC-1: 8 s at 0.02 s
    env.close()


def test_the_round_trip_gives_the_bare_envs_steps():
    bare = gym.make(ENV)
    both = SafetyGymnasium2Gymnasium(Gymnasium2SafetyGymnasium(gym.make(ENV)))
    for env in (bare, both):
        env.action_space.seed(1)
    assert np.array_equal(bare.reset(seed=2)[0], both.reset(seed=2)[0])
    for _ in range(30):
        a = bare.action_space.sample()
        both.action_space.sample()
        one, two = bare.step(a), both.step(a)
        assert len(two) == 5 and np.array_equal(one[0], two[0])
        assert one[1:4] == two[1:4] and one[4]["cost"] == two[4]["cost"]
    bare.close()
    both.close()


def test_bad_steps_are_reported():
    with pytest.raises(ParameterError, match="info\\['cost'\\]"):
        env = Gymnasium2SafetyGymnasium(NoCost())
        env.reset()
        env.step(np.zeros(1))
    with pytest.raises(ParameterError, match="6 entries"):
        env = SafetyGymnasium2Gymnasium(NoCost())
        env.reset()
        env.step(np.zeros(1))


def test_the_module_imports_no_torch():
    assert imported_after("import hri_safety_gym.wrappers.cost_tuple",
                          ("torch", "stable_baselines3")) == []


def test_the_documented_example_runs():
    page = (Path(__file__).resolve().parents[2] / "docs" / "rl.md").read_text()
    blocks = [b for b in re.findall(r"```python\n(.*?)```", page, re.S)
              if "Gymnasium2SafetyGymnasium" in b]
    assert len(blocks) == 1
    namespace: dict = {}
    exec(compile(blocks[0], "docs/rl.md", "exec"), namespace)
    assert namespace["episode_cost"] >= 0.0 and "cost" in namespace["info"]
