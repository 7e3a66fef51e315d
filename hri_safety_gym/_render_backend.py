"""The headless render backend, chosen quietly before MuJoCo or dm_control load.

dm_control picks its OpenGL backend when imported and, without ``MUJOCO_GL`` and without a
display, first tries GLFW, which prints "The DISPLAY environment variable is missing". On Linux
with neither ``MUJOCO_GL`` nor a display, :func:`choose` sets ``MUJOCO_GL`` (and
``PYOPENGL_PLATFORM``) to the first of EGL and OSMesa whose library is installed. An explicit
``MUJOCO_GL`` or a display is always left alone.
"""

from __future__ import annotations

import ctypes.util
import os
import sys

HEADLESS_BACKENDS = (("egl", "EGL"), ("osmesa", "OSMesa"))
"""(``MUJOCO_GL`` value, library name) in order of preference."""

BACKENDS = ("egl", "osmesa", "glfw")
"""The ``MUJOCO_GL`` values both MuJoCo and dm_control accept: the headless ones, then GLFW (a
display)."""

chosen: str | None = None
"""The backend :func:`choose` set, or None when ``MUJOCO_GL`` or a display decided."""


def choose(environ: dict[str, str] | None = None, platform: str = sys.platform) -> str | None:
    """Set ``MUJOCO_GL`` in ``environ`` (default ``os.environ``) for a headless Linux machine;
    return the backend set, or None if nothing was set."""
    global chosen
    env = os.environ if environ is None else environ
    if platform != "linux" or any(env.get(k) for k in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")):
        return None
    for backend, library in HEADLESS_BACKENDS:
        if ctypes.util.find_library(library):
            env["MUJOCO_GL"] = backend
            env.setdefault("PYOPENGL_PLATFORM", backend)
            chosen = backend
            return backend
    return None


def describe() -> str:
    """One line on the render backend in use (for ``--verbose``)."""
    if chosen is not None:
        return f"render backend: {chosen} (chosen: MUJOCO_GL unset and no display)"
    if os.environ.get("MUJOCO_GL"):
        return f"render backend: {os.environ['MUJOCO_GL']} (MUJOCO_GL)"
    return "render backend: MuJoCo's default (a display is present)"


def invalid_backend_hint(error: BaseException) -> str | None:
    """One line on what to set when ``error`` is MuJoCo's or dm_control's refusal of
    ``MUJOCO_GL`` (a ``RuntimeError`` on their import); None for any other error."""
    if not isinstance(error, RuntimeError) or "MUJOCO_GL" not in str(error):
        return None
    value = os.environ.get("MUJOCO_GL", "")
    return (f"MUJOCO_GL={value!r} is not a render backend MuJoCo can use; set it to one of "
            f"{', '.join(BACKENDS)} (egl or osmesa without a display) or unset it")
