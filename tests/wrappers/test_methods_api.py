"""The foundation's API suite over every id x every method of make_method, and vector envs."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs import ENV_IDS
from hri_safety_gym.methods import METHOD_NAMES, make_method

SHORT = {"max_episode_seconds": 1.0}
PAIRS = [(env_id, method) for env_id in ENV_IDS for method in METHOD_NAMES if method != "none"]


def _make(env_id: str, method: str) -> gym.Env:
    return make_method(method, gym.make(env_id, **SHORT))


def _rollout(env: gym.Env, steps: int = 25) -> tuple[np.ndarray, list[float]]:
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=7)
    observations, scales = [obs], []
    for _ in range(steps):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        observations.append(obs)
        scales.append(info["filter"]["scale"])
        if terminated or truncated:
            break
    return np.array(observations), scales


@pytest.mark.parametrize("env_id, method", PAIRS)
def test_wrapped_env_passes_the_api_suite(env_id, method):
    env = _make(env_id, method)
    check_env(env, skip_render_check=True)
    assert env.action_space == env.unwrapped.action_space
    a, sa = _rollout(env)
    b, sb = _rollout(_make(env_id, method))
    np.testing.assert_array_equal(a, b)
    assert sa == sb and all(0.0 <= s <= 1.0 for s in sa)
    clone = pickle.loads(pickle.dumps(env))
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    np.testing.assert_allclose(env.step(action)[0], clone.step(action)[0])


@pytest.mark.parametrize("method", ["M-4", "GVM-SI", "M-4+Withdrawal"])
@pytest.mark.parametrize("vec", ["dummy", "subproc"])
def test_sb3_policy_runs_wrapped_in_vector_envs(method, vec):
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    vec_cls = DummyVecEnv if vec == "dummy" else SubprocVecEnv
    venv = make_vec_env(lambda: _make("HRISafety/Setup2-v1", method), n_envs=2, seed=0,
                        vec_env_cls=vec_cls)
    model = sb3.PPO("MlpPolicy", venv, n_steps=16, batch_size=16, seed=0, device="cpu")
    obs = venv.reset()
    for _ in range(10):
        action, _ = model.predict(obs)
        obs, _, _, infos = venv.step(action)
        assert all(info["filter"]["method"] == method for info in infos)
    venv.close()
