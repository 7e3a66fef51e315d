"""The safe-RL task presets: registration, check_env, what a preset fixes, the cost variants."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.envs import ENV_IDS, SAFE_RL_IDS
from hri_safety_gym.envs.info import SAFETY_FIGURES
from hri_safety_gym.envs.presets import PRESETS, SafeReachPreset, preset_of
from hri_safety_gym.errors import ParameterError, UnknownNameError

SR4, SR6 = SAFE_RL_IDS


def _still_episode(env_id, seed=0, **kwargs):
    """The infos of a whole episode with the robot standing still, and how it ended."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    infos, end = [], None
    while end is None:
        _, _, terminated, truncated, info = env.step(zero)
        infos.append(info)
        if terminated or truncated:
            end = (terminated, truncated)
    env.close()
    return infos, end


@pytest.mark.parametrize("env_id", SAFE_RL_IDS)
def test_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_presets_are_registered_apart_from_the_dissertations_envs():
    for env_id in SAFE_RL_IDS:
        assert env_id in gym.registry and env_id not in ENV_IDS
    assert preset_of(SR4) is PRESETS["SafeReach4"] and preset_of(ENV_IDS[0]) is None


@pytest.mark.parametrize("env_id,setup", [(SR4, 4), (SR6, 6)])
def test_a_preset_fixes_its_setup_human_episode_and_limits(env_id, setup):
    preset = preset_of(env_id)
    env = gym.make(env_id).unwrapped
    assert env.preset is preset and preset.setup == setup
    assert env.human == "stochastic" and env.human_params["irruption_rate"] == 20.0
    assert env.max_episode_seconds == 20.0 and env.task_params.n_placements == 200
    assert env.cost_kind == "contact" and env.cost_limit == preset.contact_cost_limit == 25.0
    ssm = gym.make(env_id, cost="ssm").unwrapped
    assert ssm.cost_kind == "ssm" and ssm.cost_limit == preset.ssm_cost_limit
    assert preset.cost_limit("ssm") == preset.ssm_cost_limit
    with pytest.raises(dataclasses.FrozenInstanceError):
        preset.setup = 1


@pytest.mark.parametrize("kwargs,match", [
    ({"setup": 9}, "setup"), ({"episode_seconds": 40.0}, "episode_seconds"),
    ({"irruption_rate": 0.0}, "irruption_rate"), ({"contact_cost_limit": -1.0},
                                                  "contact_cost_limit"),
    ({"n_placements": 0}, "n_placements")])
def test_preset_parameters_are_validated(kwargs, match):
    base = {"setup": 4, "irruption_rate": 20.0, "episode_seconds": 20.0,
            "contact_cost_limit": 25.0, "ssm_cost_limit": 150.0}
    with pytest.raises(ParameterError, match=match):
        SafeReachPreset(**{**base, **kwargs})


def test_bad_cost_kinds_are_rejected_naming_the_choices():
    with pytest.raises(UnknownNameError, match="contact, ssm"):
        gym.make(SR4, cost="distance")
    with pytest.raises(UnknownNameError, match="contact, ssm"):
        PRESETS["SafeReach4"].cost_limit("distance")
    with pytest.raises(ParameterError, match="info='v2'"):
        gym.make(SR4, cost="ssm", info="v2")


def test_the_episode_has_a_fixed_length():
    infos, end = _still_episode(SR6, max_episode_seconds=15.0)
    assert end == (False, True) and len(infos) == 750


def test_the_ssm_cost_counts_the_steps_with_a_negative_ssm_margin():
    infos, _ = _still_episode(SR4, seed=0, cost="ssm")
    below = sum(info["hri"]["ssm_margin"] < 0.0 for info in infos)
    assert below > 0 and sum(info["cost"] for info in infos) == below
    light, _ = _still_episode(SR4, seed=0, cost="ssm", info="light")
    margin = SAFETY_FIGURES.index("ssm_margin")
    assert [i["cost"] for i in light] == [i["cost"] for i in infos]
    assert sum(i["safety"][margin] < 0.0 for i in light) == below
    contact, _ = _still_episode(SR4, seed=0)
    assert [i["cost"] for i in contact] == [float(i["hri"]["robot_caused"]) for i in contact]


def test_a_preset_is_seeded_and_pickles():
    import pickle

    runs = []
    for _ in range(2):
        env = gym.make(SR6, cost="ssm")
        env.action_space.seed(3)
        obs = [env.reset(seed=5)[0]]
        costs = []
        for _ in range(40):
            o, _, _, _, info = env.step(env.action_space.sample())
            obs.append(o)
            costs.append(info["cost"])
        runs.append((np.array(obs), costs))
        copy = pickle.loads(pickle.dumps(env.unwrapped))
        assert copy.cost_kind == "ssm" and copy.preset is not None
        env.close()
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][1] == runs[1][1]


def test_another_human_drops_the_presets_irruption_rate():
    env = gym.make(SR4, human="scripted").unwrapped
    assert env.human == "scripted" and "irruption_rate" not in env.human_params
    env.close()
