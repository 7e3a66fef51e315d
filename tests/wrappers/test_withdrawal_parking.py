"""Withdrawal's parking position: the caller's, else the env layout's, else the default."""

from __future__ import annotations

import math
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs.layouts import SETUP_LAYOUTS, SETUPS_V2
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.methods import make_method
from hri_safety_gym.wrappers import Withdrawal
from hri_safety_gym.wrappers.withdrawal import DEFAULT_PARKING, layout_parking

PARKED = (0.15, -0.23, 1.025)


def _parking(env: gym.Env, **kwargs: object) -> np.ndarray:
    wrapped = make_method("M-4+Withdrawal", env, **kwargs)
    assert isinstance(wrapped, Withdrawal)
    return wrapped.logic.parking_position


def _setup3(parking: tuple[float, float, float] | None = PARKED) -> gym.Env:
    return gym.make("HRISafety/Setup3-v3", max_episode_seconds=2.0,
                    layout=replace(SETUPS_V2[2], parking_position=parking))


def test_a_layout_parking_position_is_read_by_withdrawal():
    env = _setup3()
    assert layout_parking(env) == PARKED
    np.testing.assert_allclose(_parking(env), PARKED)


@pytest.mark.parametrize("env_id", ["HRISafety/Setup3-v3", "HRISafety/Setup3-v2",
                                    "HRISafety/Setup1-v3", "HRISafety/TC1-v3"])
def test_the_shipped_ids_park_at_the_default(env_id):
    env = gym.make(env_id, max_episode_seconds=2.0)
    assert layout_parking(env) is None
    np.testing.assert_allclose(_parking(env), DEFAULT_PARKING)


def test_no_shipped_layout_gives_a_parking_position():
    assert all(layout.parking_position is None
               for layouts in SETUP_LAYOUTS.values() for layout in layouts)


def test_a_passed_parking_position_wins_over_the_layout():
    np.testing.assert_allclose(_parking(_setup3(), parking_position=(0.2, -0.1, 1.0)),
                               (0.2, -0.1, 1.0))


@pytest.mark.parametrize("bad", [(0.2, -0.1), (0.2, -0.1, math.nan), (0.2, -0.1, math.inf),
                                 ("a", 0.0, 1.0), ((0.2,), -0.1, 1.0)])
def test_a_layout_parking_position_is_three_finite_coordinates(bad):
    with pytest.raises(ParameterError, match="parking_position"):
        replace(SETUPS_V2[2], parking_position=bad)
