"""The RL env stack without Stable-Baselines3: action rescaling, the absent human, metrics key."""


import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.rl import (
    TASK_ARM_JOINTS,
    NormalizedVelocityAction,
    make_eval_env,
    make_training_env,
)
from tests.imports import imported_after

ENV = "HRISafety/Setup1-v1"
SHORT = {"n_placements": 1, "max_episode_seconds": 0.2}


def test_importing_rl_does_not_import_torch_or_sb3():
    assert imported_after("import hri_safety_gym.rl",
                          ("torch", "stable_baselines3", "mujoco")) == []


def test_normalised_action_maps_linearly_onto_the_chosen_joints():
    env = NormalizedVelocityAction(gym.make(ENV, **SHORT), speed_fraction=0.5,
                                   joints=TASK_ARM_JOINTS)
    high = env.unwrapped.action_space.high
    assert env.action_space.shape == (len(TASK_ARM_JOINTS),)
    a = np.linspace(-1.0, 1.0, len(TASK_ARM_JOINTS))
    qdot = env.action(a)
    np.testing.assert_allclose(qdot[:9], a * 0.5 * high[:9], rtol=1e-6)
    np.testing.assert_array_equal(qdot[9:], 0.0)
    env.close()


def test_out_of_range_normalised_action_raises_instead_of_clipping():
    env = NormalizedVelocityAction(gym.make(ENV, **SHORT))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"outside \[-1, 1\]"):
        env.step(np.full(16, 1.5, dtype=np.float32))
    env.close()


@pytest.mark.parametrize("kwargs", [{"speed_fraction": 0.0}, {"speed_fraction": 1.5},
                                    {"joints": (0, 0)}, {"joints": (16,)}, {"joints": ()}])
def test_bad_wrapper_parameters_are_rejected(kwargs):
    with pytest.raises(ParameterError):
        NormalizedVelocityAction(gym.make(ENV, **SHORT), **kwargs)


def test_training_env_runs_an_episode_with_the_filter_and_moves_the_metrics():
    env = make_training_env(ENV, "M-4", seed=0, speed_fraction=0.3, **SHORT)
    env.reset(seed=0)
    done, info = False, {}
    while not done:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        done = terminated or truncated
        assert info["filter"]["method"] == "M-4"
        assert reward == pytest.approx(info["reward_progress"] + info["reward_placement"]
                                       + info["reward_action"])
    assert "episode" not in info
    assert info["hri_episode"]["placements_done"] == 0
    env.close()


def test_without_human_no_distance_is_detected():
    env = make_eval_env(ENV, "none", human="none", **SHORT)
    _, info = env.reset(seed=0)
    assert info["hri"]["min_distance"] == np.inf
    env.close()


def test_hide_observation_zeroes_the_human_entries_only():
    from hri_safety_gym.rl import HUMAN_OBSERVATIONS, HideObservation

    env = HideObservation(gym.make(ENV, **SHORT))
    obs, _ = env.reset(seed=0)
    raw = env.unwrapped._observation()
    layout = env.unwrapped.obs_layout
    for name, part in layout.items():
        if name in HUMAN_OBSERVATIONS:
            np.testing.assert_array_equal(obs[part], 0.0)
        else:
            np.testing.assert_array_equal(obs[part], raw[part])
    env.close()
