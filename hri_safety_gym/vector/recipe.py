"""What each env of a batched vector env is: an env id, its keywords and a method around it."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.methods import make_method, resolve_method


@dataclass(frozen=True)
class EnvRecipe:
    """One env of a batched vector env:
    ``make_method(method, gym.make(env_id, info="light", **env_kwargs), **method_kwargs)``.

    A worker process builds its envs from the recipe, so ``method`` is a spec every process
    can resolve: a built-in name, an entry point or ``package.module:attribute`` (a name given
    to :func:`~hri_safety_gym.methods.register_method` is known in the main process only).

    Attributes:
        env_id: a registered id, e.g. ``"HRISafety/Setup1-v3"``.
        env_kwargs: keyword arguments of ``gym.make`` (``info`` defaults to ``"light"``,
            which gives ``info["safety"]``).
        method: a method spec of :func:`~hri_safety_gym.methods.make_method` ("none": the
            bare env).
        method_kwargs: the method's keyword arguments.
    """

    env_id: str
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    method: str = "none"
    method_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.env_id, str) or not self.env_id:
            raise ParameterError(f"env_id must be a registered env id (a str), got "
                                 f"{self.env_id!r}")
        resolve_method(self.method)     # a bad spec fails here, not in the workers

    def __call__(self, index: int) -> gym.Env:
        """The env of index ``index`` (every index gets the same env; reset seeds differ)."""
        env = gym.make(self.env_id, **{"info": "light", **self.env_kwargs})
        return make_method(self.method, env, **self.method_kwargs)
