"""The shared-memory arrays of a batched vector env: one block, one numpy view per field.

The main process writes the actions, the workers write everything else, each worker only the
rows of its own envs; a wake-up byte on a pipe orders the writes (written before the byte is
sent, read after it is received).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from multiprocessing import shared_memory

import numpy as np

ALIGN = 64
"""Byte alignment of every field in the block (a cache line)."""


@dataclass(frozen=True)
class Layout:
    """The fields of the block: ``name -> (shape, dtype string)``, the first axis the env index.

    Attributes:
        fields: the fields in block order.
    """

    fields: tuple[tuple[str, tuple[int, ...], str], ...]

    def offsets(self) -> tuple[dict[str, int], int]:
        """``(byte offset of each field, total bytes)``."""
        offsets, total = {}, 0
        for name, shape, dtype in self.fields:
            offsets[name] = total
            size = int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize
            total += -(-size // ALIGN) * ALIGN
        return offsets, max(total, ALIGN)


def vector_layout(num_envs: int, obs_shape: tuple[int, ...], obs_dtype: str,
                  action_shape: tuple[int, ...], action_dtype: str, num_info: int,
                  num_safety: int) -> Layout:
    """The layout of a batched env of ``num_envs`` envs: actions, observations, rewards,
    terminated / truncated flags, ``num_info`` scalar info values with their presence flags,
    the ``num_safety`` safety figures, and the same of an episode's last step (``final_*``,
    for the same-step autoreset)."""
    n = num_envs
    return Layout((
        ("actions", (n, *action_shape), action_dtype),
        ("obs", (n, *obs_shape), obs_dtype),
        ("rewards", (n,), "float64"),
        ("terminated", (n,), "bool"),
        ("truncated", (n,), "bool"),
        ("info", (n, num_info), "float64"),
        ("info_present", (n, num_info), "bool"),
        ("safety", (n, num_safety), "float64"),
        ("safety_present", (n,), "bool"),
        ("final", (n,), "bool"),
        ("final_obs", (n, *obs_shape), obs_dtype),
        ("final_info", (n, num_info), "float64"),
        ("final_info_present", (n, num_info), "bool"),
        ("final_safety", (n, num_safety), "float64"),
        ("final_safety_present", (n,), "bool"),
    ))


class SharedArrays:
    """The block of a :class:`Layout` in shared memory and its numpy views (attributes named
    as the fields).

    Args:
        layout: the fields.
        name: attach to this existing block (a worker); None creates one (the main process,
            which alone unlinks it in :meth:`close`).
    """

    actions: np.ndarray
    obs: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    info: np.ndarray
    info_present: np.ndarray
    safety: np.ndarray
    safety_present: np.ndarray
    final: np.ndarray
    final_obs: np.ndarray
    final_info: np.ndarray
    final_info_present: np.ndarray
    final_safety: np.ndarray
    final_safety_present: np.ndarray

    def __init__(self, layout: Layout, name: str | None = None) -> None:
        offsets, total = layout.offsets()
        self.owner = name is None
        self.memory = shared_memory.SharedMemory(name=name, create=self.owner,
                                                 size=total if self.owner else 0)
        self.name = self.memory.name
        self.arrays: dict[str, np.ndarray] = {}
        for field, shape, dtype in layout.fields:
            array = np.ndarray(shape, dtype=dtype, buffer=self.memory.buf,
                               offset=offsets[field])
            if self.owner:
                array.fill(0)
            self.arrays[field] = array
            setattr(self, field, array)

    def close(self) -> None:
        """Drop the views and close the block (the creator also unlinks it)."""
        for field in self.arrays:
            delattr(self, field)
        self.arrays.clear()
        with contextlib.suppress(BufferError):  # a view still held (copy=False) keeps the map
            self.memory.close()
        if self.owner:
            with contextlib.suppress(FileNotFoundError):
                self.memory.unlink()
