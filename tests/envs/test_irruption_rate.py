"""The stochastic human irrupts up to 60 times a minute within the hand limits."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs import SETUP_IDS
from hri_safety_gym.envs.human.segments import SEGMENTS
from hri_safety_gym.envs.human.stochastic import MAX_IRRUPTION_RATE, StochasticHumanParams
from hri_safety_gym.envs.layouts import ROBOT_TARGETS
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation.rollout import rollout
from tests.envs.test_human_motion import SK, _stochastic

RATE = 500.0   # Hz, sampling of the motion (the tables are 100 Hz cubic Hermite)
SECONDS = 60.0
HURRIED = {"irruption_duration": (0.1, 0.2), "irruption_hold": (0.0, 0.1)}
"""Irruptions as quick as the hand limits allow, with (almost) no hold."""
ARM = {SEGMENTS.index(n) for n in ("RightUpperArm", "RightForeArm", "RightHand")}


def test_the_limit_is_at_least_sixty_a_minute():
    assert MAX_IRRUPTION_RATE >= 60.0
    assert StochasticHumanParams(irruption_rate=MAX_IRRUPTION_RATE).irruption_rate == 60.0
    with pytest.raises(ParameterError, match=r"irruption_rate must be in \[0.0, 60.0\]"):
        StochasticHumanParams(irruption_rate=MAX_IRRUPTION_RATE + 0.5)


def _play(rate: float, seed: int, **params: object):
    """60 s of the motion at RATE, the robot's target changing every 3 s: the motion, the
    (n, 23, 2, 3) end points and their velocities."""
    motion = _stochastic(irruption_rate=rate, **params)
    motion.reset(np.random.default_rng(seed))
    frames, velocities = [], []
    for t in np.arange(0.0, SECONDS, 1.0 / RATE):
        motion.observe(ROBOT_TARGETS[int(t // 3.0) % len(ROBOT_TARGETS)], np.zeros(3))
        frames.append(motion.endpoints(t))
        velocities.append(motion.velocities(t))
    return motion, np.array(frames), np.array(velocities)


@pytest.mark.parametrize("params", [{}, HURRIED], ids=["default", "hurried"])
@pytest.mark.parametrize("rate", sorted({60.0, MAX_IRRUPTION_RATE}))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_at_the_highest_rates_the_hand_keeps_its_limits_and_the_body_stays_valid(
        rate, seed, params):
    motion, frames, velocities = _play(rate, seed, **params)
    p = motion.params
    actions = [a for a in motion.actions if a.start < SECONDS]
    irruptions = [a for a in actions if a.kind == "irruption"]
    # the rate is high: back-to-back irruptions (more than the 30/min cap of before allowed)
    assert len(irruptions) >= (25 if not params else 40)
    back_to_back = sum(b.kind == a.kind == "irruption" and b.start == a.end
                       for a, b in itertools.pairwise(actions))
    assert back_to_back >= len(irruptions) // 2
    # the palm (what the limits are documented for) within the speed and acceleration limits
    palm = SK.palm_position(frames, motion.arm)
    speed = np.linalg.norm(np.diff(palm, axis=0), axis=1) * RATE
    accel = np.linalg.norm(np.diff(palm, 2, axis=0), axis=1) * RATE**2
    assert speed.max() <= p.max_hand_speed, speed.max()
    assert accel.max() <= p.max_hand_acceleration, accel.max()
    assert speed.max() > 0.9 * p.max_hand_speed   # the limits bind: the reaches are quick
    # between actions the hand is at rest at a box (to the 100 Hz tabulation, 1 mm/s): no
    # jump in velocity where one irruption follows another
    hand = SEGMENTS.index("RightHand")
    for a in actions[:-1]:
        for t in (a.end, a.end + 1e-6):
            assert np.abs(motion.velocities(t)[hand]).max() < 5e-3
    # the body stays valid: finite, rigid segments, only the moving arm moves, no jump
    assert np.all(np.isfinite(frames)) and np.all(np.isfinite(velocities))
    lengths = np.linalg.norm(frames[:, :, 1] - frames[:, :, 0], axis=-1)
    np.testing.assert_allclose(lengths, np.broadcast_to(lengths[0], lengths.shape),
                               atol=1e-5)   # rigid to the interpolation between 100 Hz samples
    still = [i for i in range(len(SEGMENTS)) if i not in ARM]
    np.testing.assert_allclose(frames[:, still], np.broadcast_to(frames[0, still],
                                                                 frames[:, still].shape),
                               atol=1e-12)
    assert np.abs(np.diff(frames, axis=0)).max() * RATE < 3.0
    # every irruption reaches toward the target and comes back to its box
    for a in irruptions:
        assert np.linalg.norm(a.point - motion.targets[a.box]) <= p.irruption_reach + 1e-9


def test_the_env_runs_at_the_highest_rate():
    env = gym.make(SETUP_IDS[2], human="stochastic", irruption_rate=MAX_IRRUPTION_RATE,
                   max_episode_seconds=3.0)
    info = rollout(env, lambda obs: np.zeros(16, dtype=np.float32), seed=0)[-1]
    assert info["time"] == pytest.approx(3.0)
