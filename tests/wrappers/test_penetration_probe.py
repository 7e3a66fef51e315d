"""The penetration probe on the simulator's own penetrating states: TC-3..TC-6 with no method run
the robot's hand into the human; in every state with a signed distance below -2 mm each filter,
seen through both sensors, refuses a command that drives the contact point into the human along
the true contact normal, and M-3 (suit and depth) lets the reverse command move (M-4 may hold it:
the least-squares withdrawal also moves other robot points toward the human)."""

from __future__ import annotations

from functools import cache

import gymnasium as gym
import numpy as np
import pytest

from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.safety.perception import depth_view
from tests.safety.test_penetration import FILTERS


@cache
def _penetrating_states(env_id: str) -> tuple:
    env = gym.make(env_id)
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    states = []
    for _ in range(600):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        closest = env.unwrapped.sim.closest
        if closest is not None and closest.distance < -0.002:
            state = env.unwrapped.safety_state()
            # the normal is MuJoCo's contact frame, oriented robot -> human
            contact = env.unwrapped.sim.data.contact
            k = int(np.argmin(contact.dist))
            sign = 1.0 if env.unwrapped.sim.is_robot_geom[contact.geom[k][0]] else -1.0
            np.testing.assert_allclose(state.closest_normal, sign * contact.frame[k, :3])
            states.append(state)
        if terminated or truncated:
            break
    env.close()
    return tuple(states)


@pytest.mark.parametrize("env_id", ["HRISafety/TC3-v1", "HRISafety/TC4-v1", "HRISafety/TC5-v1",
                                    "HRISafety/TC6-v1"])
@pytest.mark.parametrize("sensor", ["suit", "depth"])
def test_no_filter_pushes_into_a_penetrated_human(env_id, sensor):
    states = _penetrating_states(env_id)
    assert len(states) >= 5, "the probe needs penetrating states"
    for state in states:
        assert state.closest_distance < -0.002
        seen = depth_view(state) if sensor == "depth" else state
        normal, jac = seen.closest_normal, seen.closest_jacobian
        into = np.linalg.pinv(jac) @ (0.2 * normal)
        for name, make in FILTERS.items():
            result = make().scale(seen, into, 0.02)
            assert result.scale * float(normal @ jac @ into) <= 1e-12, (name, sensor)
        assert FILTERS["M-3"]().scale(seen, -into, 0.02).scale > 0.0, sensor
