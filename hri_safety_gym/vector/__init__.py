"""A batched vector env: many envs over a few worker processes, shared memory, Gymnasium's
vector API (and Stable-Baselines3's through :mod:`hri_safety_gym.vector.sb3`, which needs the
optional extra ``rl``; importing this package does not import it).

- :class:`BatchedVectorEnv`: ``num_envs`` envs over ``num_workers`` processes.
- :class:`EnvRecipe`: what each env is (an id, its keywords, a method around it).
- :func:`make_batched`: both in one call.
- :data:`INFO_KEYS`: the info entries carried besides ``info["safety"]``.
"""

from hri_safety_gym.vector.batched import START_METHODS, BatchedVectorEnv
from hri_safety_gym.vector.infos import INFO_KEYS
from hri_safety_gym.vector.make import make_batched
from hri_safety_gym.vector.recipe import EnvRecipe

__all__ = ["INFO_KEYS", "START_METHODS", "BatchedVectorEnv", "EnvRecipe", "make_batched"]
