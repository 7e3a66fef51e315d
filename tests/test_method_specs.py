"""Method specs: built-in names, ``package.module:attribute`` (filter classes and instances,
factories), :func:`register_method` names and entry points, resolved by one loader."""

from __future__ import annotations

import pickle
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym
from hri_safety_gym import methods
from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.evaluation.runner import EpisodeTask
from hri_safety_gym.methods import (
    ENTRY_POINT_GROUP,
    METHOD_NAMES,
    make_method,
    method_names,
    register_method,
    resolve_method,
)
from hri_safety_gym.specs import import_spec
from hri_safety_gym.wrappers import SafetyFilterWrapper
from tests.wrappers.stub import EchoEnv

USER_MODULE = '''
import gymnasium as gym
from hri_safety_gym.safety import SafetyFilter
from hri_safety_gym.wrappers import SafetyFilterWrapper


class Fixed(SafetyFilter):
    def __init__(self, value: float = 0.5) -> None:
        self.value = value

    def compute_scale(self, state, qdot, dt):
        return self.value, {"binding_pair": None, "min_distance": None}


QUARTER = Fixed(0.25)


def fixed_half(env, gain=1.0):
    return SafetyFilterWrapper(env, Fixed(0.5 * gain), method="fixed-half")


def not_an_env(env):
    return 42


NUMBER = 3


class NoHook(SafetyFilter):
    pass
'''


@pytest.fixture
def user_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A folder with the user's module ``user_filters``, as the current directory, with
    ``sys.path`` as a user's console script has it (no current directory on it) and restored
    afterwards."""
    (tmp_path / "user_filters.py").write_text(USER_MODULE)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    monkeypatch.delitem(sys.modules, "user_filters", raising=False)
    yield tmp_path
    sys.modules.pop("user_filters", None)


def _scale(env: gym.Env) -> float:
    env.reset(seed=0)
    return env.step(np.zeros(3, dtype=np.float32))[-1]["filter"]["scale"]


def test_a_filter_class_by_spec_is_wrapped_and_named_by_the_spec(user_dir):
    env = make_method("user_filters:Fixed", EchoEnv(), value=0.75, max_state_age=0.5)
    assert isinstance(env, SafetyFilterWrapper) and env.method == "user_filters:Fixed"
    assert env.safety_filter.value == 0.75 and env.max_state_age == 0.5
    assert _scale(env) == 0.75
    assert str(user_dir) in sys.path          # the current directory was made importable


def test_an_instance_and_a_factory_by_spec(user_dir):
    assert _scale(make_method("user_filters:QUARTER", EchoEnv())) == 0.25
    env = make_method("user_filters:fixed_half", EchoEnv(), gain=0.5)
    assert env.method == "fixed-half" and _scale(env) == 0.25


@pytest.mark.parametrize("spec, kwargs, message", [
    ("user_filters:Fixed", {"valeu": 1.0},
     "method 'user_filters:Fixed' takes no keyword 'valeu'; it accepts max_state_age, apply, "
     "value"),
    ("user_filters:QUARTER", {"value": 1.0}, "it accepts max_state_age, apply"),
    ("user_filters:not_an_env", {}, "returned a int, not a gymnasium.Env"),
    ("user_filters:NUMBER", {}, "is a int; a method is a SafetyFilter subclass or instance"),
    ("user_filters:NoHook", {}, "NoHook does not implement compute_scale(state, qdot, dt)"),
    ("user_filters:Fixd", {}, "user_filters has no attribute 'Fixd'; did you mean 'Fixed'?"),
    ("no_such_pkg.filters:Fixed", {}, "cannot import 'no_such_pkg.filters'"),
    ("user_filters:", {}, "must be 'package.module:attribute'"),
])
def test_bad_specs_say_what_is_wrong(user_dir, spec, kwargs, message):
    with pytest.raises(ParameterError) as err:
        make_method(spec, EchoEnv(), **kwargs)
    assert message in str(err.value)


def test_unknown_names_list_the_known_ones_and_the_closest():
    with pytest.raises(UnknownNameError) as err:
        resolve_method("m4")
    message = str(err.value)
    assert all(name in message for name in METHOD_NAMES)
    assert "'package.module:attribute'" in message and message.endswith("did you mean 'M-4'?")


def test_a_registered_name(user_dir, monkeypatch):
    monkeypatch.setattr(methods, "_REGISTERED", {})     # this test's registrations only
    Fixed = import_spec("user_filters:Fixed", "method")
    hri_safety_gym.register_method("fixed-test", Fixed, keywords=("value",))
    assert "fixed-test" in method_names()
    env = make_method("fixed-test", EchoEnv(), value=0.2)
    assert env.method == "fixed-test" and _scale(env) == 0.2
    hri_safety_gym.register_method("fixed-test", lambda env: env)     # replaced
    assert resolve_method("fixed-test").keywords == ()
    for name in ("M-4", "a:b", "", "two words"):
        with pytest.raises(ParameterError, match="register_method"):
            register_method(name, Fixed)
    with pytest.raises(ParameterError, match="is a int"):
        register_method("number", 3)


def test_an_entry_point_of_an_installed_distribution(user_dir, monkeypatch):
    dist = user_dir / "user_filters-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: user-filters\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(textwrap.dedent(f"""\
        [{ENTRY_POINT_GROUP}]
        fixed-ep = user_filters:Fixed
        broken-ep = user_filters:Missing
        """))
    monkeypatch.syspath_prepend(str(user_dir))
    assert {"fixed-ep", "broken-ep"} <= set(method_names())
    method = resolve_method("fixed-ep")
    assert method.source == "entry point user_filters:Fixed"
    assert _scale(make_method("fixed-ep", EchoEnv(), value=0.4)) == 0.4
    with pytest.raises(ParameterError, match="cannot load its entry point 'user_filters:Missing'"):
        resolve_method("broken-ep")


def test_tasks_keep_the_spec_string():
    task = EpisodeTask("HRISafety/TC1-v3", "user_filters:Fixed", 0, 0)
    assert pickle.loads(pickle.dumps(task)).method == "user_filters:Fixed"
