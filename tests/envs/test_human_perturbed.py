"""The perturbed human (falsification's search space): a zero perturbation is the env's own
motion, every motion starts from the env's first pose, the limits are checked on the frames, and
the arm's inverse kinematics takes one elbow hint per target."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.envs import SETUP_IDS, TEST_CASE_IDS
from hri_safety_gym.envs.human.limits import MAX_HAND_SPEED
from hri_safety_gym.envs.human.perturbed import (
    Perturbation,
    PerturbedMotion,
    base_poses,
    eased_into,
)
from hri_safety_gym.envs.human.skeleton import HumanPose, skeleton_for
from hri_safety_gym.errors import ParameterError

ENVS = (TEST_CASE_IDS[0], TEST_CASE_IDS[2], TEST_CASE_IDS[4], SETUP_IDS[0], SETUP_IDS[1])
SPAN, K, R = 4.0, 4, 4


def _base(env_id):
    env = gym.make(env_id).unwrapped
    return env.motion, tuple(env.spec_scene.tables)


@pytest.mark.parametrize("env_id", ENVS)
@pytest.mark.parametrize("arm", ["right", "left"])
def test_zero_perturbation_is_the_envs_own_motion_and_keeps_the_limits(env_id, arm):
    base, tables = _base(env_id)
    motion = PerturbedMotion(base, Perturbation.from_vector(np.zeros(Perturbation.size(K, R)),
                                                            SPAN, K, R), SPAN, arm, tables)
    t = np.arange(0.0, SPAN, 0.02)
    np.testing.assert_allclose(motion.poses(t), base_poses(base)(t), atol=1e-6)
    np.testing.assert_allclose(motion.endpoints(1.23), base.endpoints(1.23), atol=1e-6)
    assert all(v == 0.0 for v in motion.violations(50.0).values())


@pytest.mark.parametrize("env_id", ENVS)
def test_every_perturbed_motion_starts_from_the_envs_first_pose(env_id):
    base, tables = _base(env_id)
    for seed in range(3):
        x = np.random.default_rng(seed).normal(0.0, 0.5, Perturbation.size(K, R))
        motion = PerturbedMotion(base, Perturbation.from_vector(x, SPAN, K, R), SPAN, "left",
                                 tables)
        np.testing.assert_allclose(motion.endpoints(0.0), base.endpoints(0.0), atol=1e-9)


def test_from_vector_maps_every_vector_into_the_bounds():
    x = np.random.default_rng(1).normal(0.0, 50.0, Perturbation.size(K, R))
    p = Perturbation.from_vector(x, SPAN, K, R, max_offset=0.5, min_gap=0.05)
    assert np.all(np.abs(p.offsets) <= 0.5)
    assert np.all(np.diff(np.concatenate([[0.0], p.knot_times, [SPAN]])) >= 0.05 - 1e-12)
    assert np.all((p.rates >= 0.0) & (p.rates <= 2.0))
    identity = Perturbation.from_vector(np.zeros(Perturbation.size(K, R)), SPAN, K, R)
    np.testing.assert_allclose(identity.knot_times, SPAN * np.arange(1, K + 1) / (K + 1))
    np.testing.assert_array_equal(identity.rates, np.ones(R))
    with pytest.raises(ParameterError):
        Perturbation.from_vector(np.zeros(3), SPAN, K, R)


def test_a_dash_beyond_the_hand_limits_is_flagged():
    base, tables = _base(TEST_CASE_IDS[0])
    x = np.zeros(Perturbation.size(K, R))
    x[:3] = (-3.0, 0.0, 0.0)       # 0.5 m toward the robot at the first knot...
    x[3 * K] = -8.0                 # ...which comes after the shortest gap (0.05 s)
    motion = PerturbedMotion(base, Perturbation.from_vector(x, SPAN, K, R), SPAN, "left", tables)
    speed, _ = motion.hand_speeds(50.0)
    assert speed > MAX_HAND_SPEED
    assert motion.violations(50.0)["hand_speed"] > 0.0


def test_eased_into_keeps_the_base_and_the_bounds():
    x = np.linspace(-1.0, 2.0, 301)
    base = np.full_like(x, 0.5)
    y = eased_into(x, base, 0.0, 1.0, band=0.1)
    assert np.all((y > -1e-12) & (y < 1.0 + 1e-12))
    assert np.all(np.diff(y) >= -1e-12)                           # monotone
    np.testing.assert_array_equal(y[(x >= 0.1) & (x <= 0.9)], x[(x >= 0.1) & (x <= 0.9)])
    np.testing.assert_array_equal(eased_into(base, base, 0.6, 1.0), base)  # base kept


def test_reach_takes_one_elbow_hint_per_target():
    sk = skeleton_for()
    pose = HumanPose.standing()
    targets = np.array([[0.35, -0.25, 1.1], [0.30, -0.30, 1.2], [0.25, -0.20, 1.0]])
    hints = np.array([[0.0, -0.35, -1.0], [0.3, -0.2, -1.0], [-0.2, -0.5, -1.0]])
    batch = sk.reach("right", targets, pose, elbow_hint=hints).q
    for target, hint, q in zip(targets, hints, batch, strict=True):
        np.testing.assert_allclose(q, sk.reach("right", target, pose, elbow_hint=hint).q,
                                   atol=1e-12)
