"""The proximity fields of ``info["hri"]`` (SSM margin, near-miss energy) step by step against
their formulas written out (tests/reference/literal_proximity.py) and the safety state."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.envs.info import SAFETY_FIGURES
from hri_safety_gym.evaluation.rollout import steps
from tests.reference import literal_proximity as literal


@pytest.fixture(scope="module")
def tc1_steps():
    """TC-1 with no method: the robot's hand sweeps through the human's (contacts)."""
    env = gym.make("HRISafety/TC1-v3")
    out = []
    for step in steps(env, seed=0):
        state = env.unwrapped.safety_state()
        speed = math.nan
        if state.has_closest_pair:
            speed = float(state.closest_normal @ state.closest_jacobian
                          @ state.robot_joint_velocities)
        out.append((step.info["hri"], speed))
    env.close()
    return out


def test_ssm_fields_follow_the_formula(tc1_steps):
    measured = 0
    for hri, robot_speed in tc1_steps:
        if math.isinf(hri["min_distance"]):
            assert hri["ssm_margin"] == math.inf and hri["ssm_separation"] == 0.0
            assert hri["ssm_robot_speed"] == 0.0 and hri["near_miss_energy_ratio"] == 0.0
            continue
        measured += 1
        assert hri["ssm_robot_speed"] == pytest.approx(robot_speed, rel=1e-9, abs=1e-12)
        expected = literal.protective_separation(hri["ssm_human_speed"], hri["ssm_robot_speed"])
        assert hri["ssm_separation"] == pytest.approx(expected, rel=1e-12)
        assert hri["ssm_margin"] == pytest.approx(hri["min_distance"] - expected, abs=1e-12)
    assert measured > 50


def test_near_miss_fields_follow_the_formula(tc1_steps):
    near = [hri for hri, _ in tc1_steps if hri["min_distance"] < 0.10]
    assert near, "TC-1 without a method comes within D_min"
    for hri in near:
        closing = literal.closing_speed(hri["ssm_robot_speed"], hri["ssm_human_speed"])
        assert hri["near_miss_closing_speed"] == pytest.approx(closing, abs=1e-12)
    assert any(hri["near_miss_energy_ratio"] > 0.0 for hri in near)
    assert all(hri["near_miss_closing_speed"] == 0.0 and hri["near_miss_energy_ratio"] == 0.0
               for hri, _ in tc1_steps if not hri["min_distance"] < 0.10)
    assert any(hri["ssm_margin"] < 0.0 for hri, _ in tc1_steps)


def test_light_info_carries_the_ssm_margin_and_near_miss_energy():
    env = gym.make("HRISafety/TC1-v3", info="light")
    _, info = env.reset(seed=0)
    assert info["safety"].shape == (len(SAFETY_FIGURES),)
    assert SAFETY_FIGURES[-2:] == ("ssm_margin", "near_miss_energy_ratio")
    assert np.isfinite(info["safety"][SAFETY_FIGURES.index("near_miss_energy_ratio")])
    env.close()
