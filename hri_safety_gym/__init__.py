"""hri-safety-gym: a Gymnasium benchmark for human safety in close-proximity HRI.

Importing this package registers the ``HRISafety/*`` environment ids. It does not import mujoco;
the simulator is loaded when an environment is made. On a Linux machine without a display and
without ``MUJOCO_GL`` it sets ``MUJOCO_GL`` to EGL or OSMesa first (see ``_render_backend``).
"""

from hri_safety_gym import _render_backend

_render_backend.choose()

from hri_safety_gym._version import __version__  # noqa: E402
from hri_safety_gym.envs import register_envs  # noqa: E402

register_envs()

__all__ = ["__version__", "register_envs"]
