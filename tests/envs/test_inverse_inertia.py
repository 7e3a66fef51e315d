"""The robot's inverse inertia: ``Simulation.inverse_inertia`` against MuJoCo's dense mass
matrix, the safety state's copy of it near the human (kept by every sensor), and the effective
mass GVM-PFL computes from it against the one the env's transient verdict uses."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs.base import CONTACT_CHECK_DISTANCE
from hri_safety_gym.safety import PowerForceMetric
from hri_safety_gym.safety.geometry import build_pairs
from hri_safety_gym.wrappers import DepthSensor, SensorLatency, SensorNoise


@pytest.fixture(scope="module")
def near_env():
    """TC-4 with the scripted robot, stepped until the human is within the contact-check
    distance (its hand is, from the start)."""
    env = gym.make("HRISafety/TC4-v2")
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    for _ in range(40):
        obs, *_ = env.step(policy.predict(obs)[0])
    closest = env.unwrapped.sim.closest
    assert closest is not None and closest.distance <= CONTACT_CHECK_DISTANCE
    yield env
    env.close()


def test_inverse_inertia_is_the_inverse_of_the_dense_mass_matrix(near_env):
    sim = near_env.unwrapped.sim
    m, d = sim.model, sim.data
    assert m.nv == len(sim.joints)          # the commanded joints are all the dofs
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    expected = np.linalg.inv(full)[np.ix_(sim.dof_index, sim.dof_index)]
    inverse = sim.inverse_inertia()
    np.testing.assert_allclose(inverse, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())
    np.testing.assert_allclose(inverse, inverse.T, rtol=0.0, atol=1e-12 * np.abs(inverse).max())


def test_the_metric_uses_the_verdicts_effective_mass(near_env):
    """GVM-PFL's m_R of the closest pair, from the state's inverse inertia, is the verdict's
    ``Simulation.effective_mass`` of that point along the normal (MuJoCo's own Jacobian)."""
    base = near_env.unwrapped
    sim, state = base.sim, base.safety_state()
    np.testing.assert_array_equal(state.robot_inverse_inertia, sim.inverse_inertia())
    pair = sim.closest
    m, d = sim.model, sim.data
    mujoco.mj_comPos(m, d)                  # MuJoCo's Jacobian of the current kinematics
    jacp = np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jacp, None, pair.robot_point, pair.robot_body)
    np.testing.assert_allclose(state.closest_jacobian, jacp[:, sim.dof_index], atol=1e-12)
    pairs = build_pairs(state)
    closest = pairs.size - 1                # the closest pair comes last
    mass = PowerForceMetric().robot_mass(state, pairs)[closest]
    assert mass == pytest.approx(sim.effective_mass(pair.robot_point, pair.robot_body,
                                                    pair.normal), rel=1e-9)


@pytest.mark.parametrize("wrap", [DepthSensor, SensorNoise, SensorLatency])
def test_sensors_keep_the_inverse_inertia(wrap):
    env = wrap(gym.make("HRISafety/TC4-v2"))
    env.reset(seed=0)                       # TC-4's hand starts within reach
    base = env.unwrapped
    assert base.safety_state().robot_inverse_inertia is not None
    np.testing.assert_array_equal(env.safety_state().robot_inverse_inertia,
                                  base.safety_state().robot_inverse_inertia)
    env.close()


def test_far_from_the_human_the_state_has_no_inverse_inertia():
    env = gym.make("HRISafety/Setup1-v2")
    env.reset(seed=0)
    closest = env.unwrapped.sim.closest
    assert closest is None or closest.distance > CONTACT_CHECK_DISTANCE
    assert env.unwrapped.safety_state().robot_inverse_inertia is None
    env.close()
