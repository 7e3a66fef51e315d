"""The headless render backend is chosen quietly only where nothing else decides."""

from __future__ import annotations

import subprocess
import sys

import pytest

from hri_safety_gym import _render_backend


@pytest.mark.parametrize("environ, platform", [({"MUJOCO_GL": "glfw"}, "linux"),
                                               ({"DISPLAY": ":0"}, "linux"),
                                               ({"WAYLAND_DISPLAY": "wayland-0"}, "linux"),
                                               ({}, "darwin")])
def test_an_explicit_backend_or_a_display_is_left_alone(environ, platform):
    env = dict(environ)
    assert _render_backend.choose(env, platform) is None
    assert env == environ


def test_a_headless_linux_machine_gets_the_first_installed_backend(monkeypatch):
    monkeypatch.setattr(_render_backend, "chosen", _render_backend.chosen)  # restored after
    monkeypatch.setattr(_render_backend.ctypes.util, "find_library",
                        lambda name: "libOSMesa.so" if name == "OSMesa" else None)
    env: dict[str, str] = {}
    assert _render_backend.choose(env, "linux") == "osmesa"
    assert env == {"MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"}
    assert "osmesa" in _render_backend.describe()


def test_nothing_installed_sets_nothing(monkeypatch):
    monkeypatch.setattr(_render_backend.ctypes.util, "find_library", lambda name: None)
    env: dict[str, str] = {}
    assert _render_backend.choose(env, "linux") is None and env == {}


def test_importing_the_package_headless_prints_no_glfw_error():
    code = ("import os; os.environ.pop('MUJOCO_GL', None); os.environ.pop('DISPLAY', None);"
            "import hri_safety_gym.envs.scenarios")
    env = {k: v for k, v in __import__("os").environ.items()
           if k not in ("MUJOCO_GL", "DISPLAY", "PYOPENGL_PLATFORM")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True)
    assert "DISPLAY" not in out.stderr and "GLFW" not in out.stderr


def test_verbose_says_which_backend(capsys):
    from hri_safety_gym.cli import main
    assert main(["--verbose", "list"]) == 0
    assert "render backend:" in capsys.readouterr().err
