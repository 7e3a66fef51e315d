"""The validity checks that run the scripted baseline: the nominal run of a setup, and every
check of a registered id.

The static checks (the scene measured on its compiled model) are in
:mod:`hri_safety_gym.envs.validity`; this module adds check 4 of its module doc, ``nominal``,
which drives the env with :class:`~hri_safety_gym.baselines.TrajectoryPolicy` (the envs are a
layer below the baselines). ``hri-safety-gym validate`` and ``evaluate``'s layout warnings call
:func:`check`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from hri_safety_gym.baselines.policies import TrajectoryPolicy
from hri_safety_gym.envs.validity import Check, Validity, check_setup, check_test_case


def nominal_run(env, seed: int = 0) -> Check:
    """Check 4: with no method the scripted task completes with no robot-human contact."""
    policy = TrajectoryPolicy(env)
    obs, info = env.reset(seed=seed)
    contacts, closest = 0, np.inf
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        contacts += bool(info["hri"]["contact"])
        closest = min(closest, info["hri"]["min_distance"])
    return Check("nominal", float(contacts), "0 contact steps, task done",
                 contacts == 0 and terminated,
                 f"{'completed' if terminated else 'not completed'} in {info['time']:.1f} s, "
                 f"min distance {closest:.3f} m")


def check(env_id: str, nominal: bool = False, **kwargs) -> Validity:
    """Every static check of a registered id (:func:`~hri_safety_gym.envs.validity.check_setup`
    or :func:`~hri_safety_gym.envs.validity.check_test_case`), and the nominal run of a setup
    with ``nominal``."""
    env = gym.make(env_id, **kwargs)
    try:
        if "/TC" in env_id:
            return check_test_case(env, env_id)
        result = check_setup(env, env_id)
        if nominal:
            result = Validity(result.env, (*result.checks, nominal_run(env)))
        return result
    finally:
        env.close()
