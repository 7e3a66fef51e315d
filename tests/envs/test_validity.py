"""The layouts' validity constraints, measured on the compiled models of the latest ids
before any method runs; the older ids stay registered with their own layouts."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines.validity import check, nominal_run
from hri_safety_gym.cli import expand_envs
from hri_safety_gym.envs import (
    ALL_IDS,
    ENV_IDS,
    LATEST,
    SETUP_IDS,
    TEST_CASE_IDS,
    latest_id,
)
from hri_safety_gym.envs.layouts import (
    SETUP3_V3,
    SETUPS,
    SETUPS_V2,
    SETUPS_V3,
    TC6_V3,
    TEST_CASES,
    TEST_CASES_V2,
    TEST_CASES_V3,
)
from hri_safety_gym.envs.validity import D_MAX, D_MIN, HOME_MARGIN


@pytest.mark.parametrize("env_id", SETUP_IDS)
def test_every_setup_is_valid_by_construction(env_id):
    """Home clearance >= D_min + 0.05 m over the human's cycle, idle limbs never the closest to
    the robot's working arm within D_max, the working hand within D_max of it."""
    result = check(env_id)
    assert result.valid, "\n".join(result.failures())
    assert result["home"].value >= D_MIN + HOME_MARGIN
    assert result["reach"].value < D_MAX
    assert result.near_share > 0.0


@pytest.mark.parametrize("env_id", SETUP_IDS)
def test_without_a_method_the_task_completes_without_contact(env_id):
    outcome = nominal_run(gym.make(env_id))
    assert outcome.holds, outcome.detail


@pytest.mark.parametrize("env_id", TEST_CASE_IDS)
def test_every_test_case_starts_outside_d_min(env_id):
    result = check(env_id)
    assert result.valid, "\n".join(result.failures())
    assert result["start"].value > D_MIN


@pytest.mark.parametrize("env_id", ["HRISafety/Setup6-v1", "HRISafety/Setup8-v1",
                                    "HRISafety/TC1-v1"])
def test_the_v1_layouts_stay_as_they_were(env_id):
    """The v1 ids keep their layouts (published numbers stay reproducible), invalid as they are."""
    assert not check(env_id).valid


def test_older_layouts_are_kept_unchanged():
    setup8 = gym.make("HRISafety/Setup8-v1").unwrapped
    assert setup8.layout is SETUPS[7]
    assert gym.make("HRISafety/Setup8-v0").unwrapped.layout is SETUPS[7]
    assert gym.make("HRISafety/Setup8-v2").unwrapped.layout is SETUPS_V2[7]
    assert gym.make("HRISafety/TC1-v1").unwrapped.layout is TEST_CASES[0]
    assert gym.make("HRISafety/TC1-v2").unwrapped.layout is TEST_CASES_V2[0]
    assert gym.make("HRISafety/Setup8-v3").unwrapped.layout is SETUPS_V2[7]
    assert gym.make("HRISafety/TC1-v3").unwrapped.layout is TEST_CASES_V2[0]
    assert gym.make("HRISafety/TC6-v2").unwrapped.layout is TEST_CASES[5]
    assert gym.make("HRISafety/TC6-v3").unwrapped.layout is TC6_V3
    assert TEST_CASES_V3[:5] == TEST_CASES_V2[:5]
    assert gym.make("HRISafety/Setup3-v2").unwrapped.layout is SETUPS_V2[2]
    assert gym.make("HRISafety/Setup3-v3").unwrapped.layout is SETUP3_V3
    assert SETUPS_V3[:2] + SETUPS_V3[3:] == SETUPS_V2[:2] + SETUPS_V2[3:]


def test_tc6_v3_starts_outside_d_max_and_the_human_starts_with_the_robot():
    """Layout version 3's TC-6: every pair farther apart than D_max until the human moves, at the
    end of the robot's start hold (0.5 s); v2's resting hand is within D_max."""
    def start(env_id):
        _, info = gym.make(env_id).reset(seed=0)
        return info["hri"]["min_distance"]

    assert start("HRISafety/TC6-v3") > D_MAX > start("HRISafety/TC6-v2")
    assert TC6_V3.human_keyframes[0][0] == TC6_V3.start_hold == 0.5


def test_ids_list_the_latest_version_and_keep_every_older_one():
    assert len(ENV_IDS) == len(LATEST) == 14
    for env_id in ENV_IDS:
        name, version = env_id.split("/")[1].split("-v")
        assert int(version) == LATEST[name]
    for env_id in ALL_IDS:
        assert env_id in gym.registry
    assert "HRISafety/TC5-v3" in ENV_IDS and "HRISafety/TC5-v2" in ALL_IDS
    assert expand_envs("Setup6") == [latest_id("Setup6")] == ["HRISafety/Setup6-v3"]
    assert expand_envs("Setup6-v1") == ["HRISafety/Setup6-v1"]
    assert expand_envs("TC4-6") == ["HRISafety/TC4-v3", "HRISafety/TC5-v3", "HRISafety/TC6-v3"]


@pytest.mark.parametrize("env_id", [SETUP_IDS[1], TEST_CASE_IDS[0]])
def test_no_human_leaves_the_robot_alone(env_id):
    """human="none": the dissertation's reference, no human in the scene."""
    env = gym.make(env_id, human="none")
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape
    assert info["hri"]["min_distance"] == np.inf
    state = env.unwrapped.safety_state()
    assert np.all(state.human_segments[..., 2] < -10.0)
    np.testing.assert_array_equal(state.human_velocities, 0.0)


def test_no_human_setup_completes_as_fast_as_the_task_allows():
    env = gym.make(SETUP_IDS[0], human="none", n_placements=5)
    outcome = nominal_run(env)
    assert outcome.holds, outcome.detail
