"""The ``info`` of a batched vector env: fixed keys, read into shared arrays by the workers and
built into Gymnasium's vector info (a dict of arrays with ``_key`` masks) by the main process.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from hri_safety_gym.envs.info import SAFETY_FIGURES
from hri_safety_gym.errors import ParameterError

INFO_KEYS: tuple[str, ...] = (
    "cost", "cost_contact_force", "time", "reward_progress", "reward_placement",
    "reward_action", "filter.scale", "filter.intervened", "filter.min_distance",
    "filter.limited", "filter.limit_scale")
"""The scalar info entries a batched env carries by default (a dot goes one dict down), besides
``info["safety"]`` (:data:`~hri_safety_gym.envs.info.SAFETY_FIGURES`, float64). An entry an
env's info lacks on a step (the reward terms on a reset, ``filter.*`` without a filter) is
masked out as Gymnasium masks it (``info["_reward_action"]``); names and strings (the method,
the binding pair, the phase, a fault) are not carried."""

BOOL_KEYS = frozenset({"filter.intervened", "filter.limited"})
"""Entries of :data:`INFO_KEYS` (or a user's list) given back as bool arrays; others float64."""

SAFETY_KEY = "safety"
"""The key of the flat safety figures (``info="light"``)."""

NUM_SAFETY = len(SAFETY_FIGURES)


def check_keys(keys: Sequence[str]) -> tuple[tuple[str, ...], ...]:
    """The paths of ``keys`` (``"filter.scale"`` -> ``("filter", "scale")``).

    Raises:
        ParameterError: an empty or repeated key, or ``"safety"`` (always carried).
    """
    paths = []
    for key in keys:
        if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
            raise ParameterError(f"info_keys: every key must be a non-empty str with "
                                 f"non-empty dot-separated parts, got {key!r}")
        if key == SAFETY_KEY:
            raise ParameterError("info_keys: 'safety' is always carried; leave it out")
        paths.append(tuple(key.split(".")))
    if len(set(paths)) != len(paths):
        raise ParameterError(f"info_keys: repeated keys in {list(keys)}")
    return tuple(paths)


def write_info(info: dict[str, Any], paths: tuple[tuple[str, ...], ...], values: np.ndarray,
               present: np.ndarray, safety: np.ndarray, safety_present: np.ndarray,
               row: int) -> None:
    """Write one env's ``info`` into row ``row`` of the shared arrays (0.0 and not present
    where a path is missing or not a number)."""
    for k, path in enumerate(paths):
        value: Any = info
        for part in path:
            value = value.get(part) if isinstance(value, dict) else None
        if isinstance(value, (bool, int, float, np.bool_, np.number)):
            values[row, k] = value
            present[row, k] = True
        else:
            values[row, k] = 0.0
            present[row, k] = False
    figures = info.get(SAFETY_KEY)
    if figures is None:
        safety[row] = 0.0
        safety_present[row] = False
    else:
        safety[row] = figures
        safety_present[row] = True


class InfoBuilder:
    """Builds Gymnasium's vector info from the shared arrays, as ``VectorEnv._add_info`` would
    from the envs' infos: one array per key that some env has, zeros where an env lacks it,
    and its ``_key`` mask; nested dicts (``filter``) nested likewise.

    Args:
        keys: the carried keys (:data:`INFO_KEYS` or a user's).
    """

    def __init__(self, keys: Sequence[str]) -> None:
        paths = check_keys(keys)
        self.columns = [(k, path, path in {tuple(b.split(".")) for b in BOOL_KEYS})
                        for k, path in enumerate(paths)]

    def build(self, values: np.ndarray, present: np.ndarray, safety: np.ndarray,
              safety_present: np.ndarray, only: np.ndarray | None = None) -> dict[str, Any]:
        """The vector info of arrays ``values`` (n, K), ``present`` (n, K), ``safety``
        (n, S) and ``safety_present`` (n,) (copied); ``only`` (n,) bool keeps these envs'
        entries alone (the others zero and masked out)."""
        values = values.copy()
        present = present.copy()
        safety_present = safety_present.copy()
        safety = safety.copy()
        if only is not None:
            present &= only[:, None]
            safety_present &= only
            values[~only] = 0.0
            safety[~only] = 0.0
        info: dict[str, Any] = {}
        any_present = np.asarray(present.any(axis=0)).tolist()
        for k, path, is_bool in self.columns:
            if not any_present[k]:
                continue
            target = info
            mask = present[:, k]
            for part in path[:-1]:
                inner = target.get(part)
                if inner is None:
                    inner = target[part] = {}
                    target[f"_{part}"] = mask.copy()
                else:
                    target[f"_{part}"] |= mask
                target = inner
            target[path[-1]] = values[:, k].astype(bool) if is_bool else values[:, k]
            target[f"_{path[-1]}"] = mask
        if safety_present.any():
            info[SAFETY_KEY] = safety
            info[f"_{SAFETY_KEY}"] = safety_present
        return info
