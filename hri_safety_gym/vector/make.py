"""One call for a batched vector env of one env id with a method."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hri_safety_gym.vector.batched import BatchedVectorEnv
from hri_safety_gym.vector.recipe import EnvRecipe


def make_batched(env_id: str, num_envs: int, num_workers: int | None = None, *,
                 method: str = "none", method_kwargs: Mapping[str, Any] | None = None,
                 vector_kwargs: Mapping[str, Any] | None = None,
                 **env_kwargs: Any) -> BatchedVectorEnv:
    """``BatchedVectorEnv(EnvRecipe(env_id, env_kwargs, method, method_kwargs), num_envs,
    num_workers, **vector_kwargs)``: ``num_envs`` copies of ``env_id`` (``info="light"``),
    each inside ``method``.

    >>> from hri_safety_gym.vector import make_batched
    >>> envs = make_batched("HRISafety/Setup1-v3", 2, 1, method="M-4", max_episode_seconds=2.0)
    >>> envs.num_envs, envs.num_workers, envs.single_action_space.shape
    (2, 1, (16,))
    >>> envs.close()
    """
    recipe = EnvRecipe(env_id, dict(env_kwargs), method, dict(method_kwargs or {}))
    return BatchedVectorEnv(recipe, num_envs, num_workers, **dict(vector_kwargs or {}))
