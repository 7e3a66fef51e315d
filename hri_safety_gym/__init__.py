"""hri-safety-gym: a Gymnasium benchmark for human safety in close-proximity HRI.

Importing this package registers the ``HRISafety/*`` environment ids. It does not import mujoco;
the simulator is loaded when an environment is made. On a Linux machine without a display and
without ``MUJOCO_GL`` it sets ``MUJOCO_GL`` to EGL or OSMesa first (see ``_render_backend``).
:func:`register_method` (of :mod:`hri_safety_gym.methods`) is loaded with the method library
when it is first used.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from hri_safety_gym import _render_backend

_render_backend.choose()

from hri_safety_gym._version import __version__  # noqa: E402
from hri_safety_gym.envs import register_envs  # noqa: E402

if TYPE_CHECKING:
    from hri_safety_gym.methods import register_method

register_envs()

_LAZY = {"register_method": "hri_safety_gym.methods"}
"""Names exported here but defined in modules that load the method library (numba, the
filters): imported on first use, so that importing the package stays light."""


def __getattr__(name: str) -> object:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'hri_safety_gym' has no attribute {name!r}")


__all__ = ["__version__", "register_envs", "register_method"]
