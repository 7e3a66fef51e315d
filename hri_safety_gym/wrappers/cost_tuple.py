"""The step with the cost in the tuple (Safety-Gymnasium's convention) and back.

Safety-Gymnasium's envs return ``obs, reward, cost, terminated, truncated, info``; Gymnasium's
(and these) ``obs, reward, terminated, truncated, info`` with the cost in ``info["cost"]``.
:class:`Gymnasium2SafetyGymnasium` turns the second form into the first, so a safe-RL library
written for Safety-Gymnasium runs these envs unchanged; :class:`SafetyGymnasium2Gymnasium` turns
a 6-tuple env back into Gymnasium's form. The names are Safety-Gymnasium's own converters'.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym

from hri_safety_gym.errors import ParameterError


class Gymnasium2SafetyGymnasium(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """``step`` returns ``obs, reward, cost, terminated, truncated, info`` with the cost taken
    from ``info["cost"]`` (which stays in ``info``); ``reset`` is unchanged.

    >>> import gymnasium as gym
    >>> import hri_safety_gym
    >>> from hri_safety_gym.wrappers import Gymnasium2SafetyGymnasium
    >>> env = Gymnasium2SafetyGymnasium(gym.make("HRISafety/TC1-v3"))
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, cost, terminated, truncated, info = env.step(env.action_space.sample())
    >>> cost == info["cost"]
    True
    >>> env.close()

    Raises (from ``step``):
        ParameterError: the wrapped env's ``info`` has no ``"cost"``.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, float, bool, bool,  # type: ignore[override]
                                         dict[str, Any]]:
        """The wrapped step with the cost as the third entry (float)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if "cost" not in info:
            raise ParameterError("Gymnasium2SafetyGymnasium needs info['cost'] from the "
                                 "wrapped env's step")
        return obs, reward, float(info["cost"]), terminated, truncated, info


class SafetyGymnasium2Gymnasium(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """``step`` of an env that returns ``obs, reward, cost, terminated, truncated, info`` (a
    Safety-Gymnasium env) as Gymnasium's 5-tuple, the cost in ``info["cost"]`` (float);
    ``reset`` is unchanged.

    Raises (from ``step``):
        ParameterError: the wrapped env's step does not return 6 entries.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """The wrapped 6-tuple step as a 5-tuple with ``info["cost"]``."""
        result = self.env.step(action)
        if len(result) != 6:
            raise ParameterError(f"SafetyGymnasium2Gymnasium needs a step of 6 entries (obs, "
                                 f"reward, cost, terminated, truncated, info), got "
                                 f"{len(result)}")
        obs, reward, cost, terminated, truncated, info = result  # type: ignore[misc]
        return obs, reward, terminated, truncated, {**info, "cost": float(cost)}
