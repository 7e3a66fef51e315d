"""The measurement's shortened collision pass gives the full margin's closest pair, always."""

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs.scene import DISTANCE_MARGIN
from hri_safety_gym.envs.simulation import MEASURE_SLACK


def _same_pair(a, b) -> bool:
    if a is None or b is None:
        return a is b
    return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize(("env_id", "min_repeated"),
                         [("HRISafety/Setup1-v2", 10), ("HRISafety/TC4-v2", 0)])
def test_measure_equals_the_full_margin_along_an_episode(env_id, min_repeated):
    """Every control step of an episode (approach, contact, retreat): the closest pair of the
    shortened pass equals the full pass's, and so does it after a wrong previous pair (a
    previous distance far below the true one forces the repeated full pass). TC-4 keeps the
    human within the slack all along, so there it is the contacts that are checked."""
    env = gym.make(env_id, max_episode_seconds=6.0)
    sim = env.unwrapped.sim
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=1)
    done, checked, repeated = False, 0, 0
    while not done:
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        done = terminated or truncated
        fast = sim.closest
        sim.measure(all_pairs=True)
        assert _same_pair(fast, sim.closest)
        full = sim.closest
        if full is not None and full.distance > MEASURE_SLACK:
            sim.closest = full._replace(distance=0.0)   # reach = MEASURE_SLACK
            sim.measure()
            assert _same_pair(full, sim.closest)
            repeated += 1
        sim.closest = fast
        checked += 1
    assert checked > 100 and repeated >= min_repeated


def test_full_pass_reports_robot_human_pairs_only():
    """The repeat rule relies on it: a pass reports no pair but robot-human ones."""
    env = gym.make("HRISafety/Setup1-v2")
    env.reset(seed=0)
    sim = env.unwrapped.sim
    sim.measure(all_pairs=True)
    geoms = sim.data.contact.geom[:sim.data.ncon]
    assert len(geoms) > 0
    robot_first = sim.is_robot_geom[geoms[:, 0]]
    other = np.where(robot_first, geoms[:, 1], geoms[:, 0])
    assert np.all(sim.is_robot_geom[geoms[:, 0]] ^ sim.is_robot_geom[geoms[:, 1]])
    assert np.all(sim.segment_of_geom[other] >= 0)
    assert np.all(sim.data.contact.dist[:sim.data.ncon] < DISTANCE_MARGIN)
