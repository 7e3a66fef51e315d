"""Stable-Baselines3's ``VecEnv`` over a :class:`~hri_safety_gym.vector.BatchedVectorEnv`.

Imports Stable-Baselines3 (the optional extra ``rl``); :mod:`hri_safety_gym.vector` does not
import this module.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.vector.batched import BatchedVectorEnv


class SB3BatchedVecEnv(VecEnv):
    """``num_envs`` envs over ``num_workers`` processes as Stable-Baselines3's ``VecEnv``.

    SB3's conventions: a step where an episode ended returns the next episode's first
    observation, the last one in ``infos[i]["terminal_observation"]``, and
    ``infos[i]["TimeLimit.truncated"]`` on every step, rewards float32 (as ``DummyVecEnv``);
    ``infos`` is a list of one dict per env with the
    carried entries (``cost``, ``safety``, the reward terms, ``filter``; the
    ``episode_keys`` on an episode's last step). Wrap it in SB3's ``VecMonitor`` for episode
    returns and lengths.

    Args:
        make_env: an :class:`~hri_safety_gym.vector.EnvRecipe` or a picklable
            ``make_env(index) -> gym.Env``.
        num_envs: envs, >= 1.
        num_workers: worker processes, in [1, num_envs].
        vector_kwargs: further :class:`~hri_safety_gym.vector.BatchedVectorEnv` arguments
            (not ``autoreset_mode``: SB3's is the same-step reset).
    """

    def __init__(self, make_env: Callable[[int], gym.Env], num_envs: int,
                 num_workers: int | None = None, **vector_kwargs: Any) -> None:
        if "autoreset_mode" in vector_kwargs:
            raise ParameterError("SB3BatchedVecEnv resets in the same step (SB3's convention); "
                                 "it takes no autoreset_mode")
        self.envs = BatchedVectorEnv(make_env, num_envs, num_workers,
                                     autoreset_mode=AutoresetMode.SAME_STEP, **vector_kwargs)
        super().__init__(num_envs, self.envs.single_observation_space,
                         self.envs.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        options = [o for o in self._options if o]
        if options and any(o != options[0] for o in options):
            raise ParameterError("SB3BatchedVecEnv resets every env with the same options")
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        obs, info = self.envs.reset(seed=seeds, options=options[0] if options else None)
        self.reset_infos = self._split(info, np.ones(self.num_envs, dtype=bool))
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        obs, rewards, terminated, truncated, info = self.envs.step(self._actions)
        dones = terminated | truncated
        final = info.get("final_info", {})
        infos = self._split(info, ~dones)
        if dones.any():
            ended = self._split(final, dones)
            for i in np.flatnonzero(dones).tolist():
                infos[i] = ended[i]
                infos[i]["terminal_observation"] = info["final_obs"][i]
        for i, timeout in enumerate((truncated & ~terminated).tolist()):
            infos[i]["TimeLimit.truncated"] = timeout
        return obs, rewards.astype(np.float32), dones, infos   # as DummyVecEnv

    def _split(self, info: dict[str, Any], rows: np.ndarray) -> list[dict[str, Any]]:
        """One dict per env from a vector info: the entries of the envs in ``rows`` that have
        them (the others get empty dicts)."""
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for key, value in info.items():
            if key.startswith("_") or key in ("final_info", "final_obs"):
                continue
            mask = info.get(f"_{key}")
            if isinstance(value, dict):
                for i, inner in enumerate(self._split(value, rows)):
                    if inner:
                        out[i][key] = inner
                continue
            for j in np.flatnonzero(rows if mask is None else rows & mask).tolist():
                item = value[j]
                out[j][key] = item.item() if isinstance(item, np.generic) else item
        return out

    def close(self) -> None:
        self.envs.close()

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return [int(i) for i in indices]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return list(self.envs.call_on(self._indices(indices), attr_name))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self.envs.call_on(self._indices(indices), "set_wrapper_attr", attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        return list(self.envs.call_on(self._indices(indices), method_name, *method_args,
                                      **method_kwargs))

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
                       ) -> list[bool]:
        return list(self.envs.call_on(self._indices(indices), is_wrapped, wrapper_class))

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs
