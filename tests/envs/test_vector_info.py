"""Gymnasium's vector envs merge the fixed-schema info of every env, whatever happens in each: a
robot-caused contact in one env and none in the other, for every method, sync and async; the
merged info equals the per-env infos of the same envs stepped alone."""

from __future__ import annotations

from functools import cache, partial

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs.info import light_info, schema_errors
from hri_safety_gym.methods import METHOD_NAMES, make_method

ENV_ID = "HRISafety/TC4-v3"
"""The scripted robot drives into the human here: robot-caused contacts without a method."""

KWARGS = {"max_episode_seconds": 6.0}
STEPS = 280
"""Vector steps compared (fewer than the 300 of an episode: no autoreset in the window)."""


@cache
def scripted_actions() -> tuple[np.ndarray, ...]:
    """The scripted robot's commands of seed 0 without a method (they reach the human)."""
    env = gym.make(ENV_ID, **KWARGS)
    env.reset(seed=0)
    policy = TrajectoryPolicy(env)
    actions = []
    caused = 0
    for _ in range(STEPS):
        action, _ = policy.predict(None)
        actions.append(action)
        caused += env.step(action)[4]["hri"]["robot_caused"]
    assert caused > 0, "the window must hold robot-caused contacts"
    return tuple(actions)


def _make(method: str, info: str = "full") -> gym.Env:
    return make_method(method, gym.make(ENV_ID, info=info, **KWARGS))


def _flat(info: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        elif not key.startswith("_"):
            out[f"{prefix}{key}"] = value
    return out


def _merged(info: dict, path: str) -> object:
    for key in path.split("."):
        info = info[key]
    return info


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["sync", "async"])
@pytest.mark.parametrize("method", METHOD_NAMES)
def test_vector_envs_merge_the_infos_of_every_step(method, mode):
    actions = scripted_actions()
    zero = np.zeros_like(actions[0])
    vector_class = gym.vector.SyncVectorEnv if mode == "sync" else gym.vector.AsyncVectorEnv
    vector = vector_class([partial(_make, method)] * 2)
    alone = [_make(method), _make(method)]
    try:
        vector.reset(seed=0)
        for i, env in enumerate(alone):
            env.reset(seed=i)
        caused = np.zeros(2, dtype=int)
        for action in actions:
            _, _, _, _, merged = vector.step(np.stack([action, zero]))
            for i, command in enumerate((action, zero)):
                info = alone[i].step(command)[4]
                assert schema_errors(info) == []
                caused[i] += info["hri"]["robot_caused"]
                for path, value in _flat(info).items():
                    got = _merged(merged, path)[i]
                    assert got == value or (isinstance(value, float) and np.isnan(value)
                                            and np.isnan(got)), (path, got, value)
        if method == "none":
            assert caused[0] > 0 and caused[1] == 0
    finally:
        vector.close()


def test_light_info_is_flat():
    env = _make("none", info="light")
    _, info = env.reset(seed=0)
    assert "hri" not in info and info["safety"].dtype == np.float64
    full = _make("none")
    full.reset(seed=0)
    for action in scripted_actions()[:150]:
        light = env.step(action)[4]
        np.testing.assert_array_equal(light["safety"],
                                      light_info(full.step(action)[4])["safety"])
