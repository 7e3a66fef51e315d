"""make_method takes ``(env, **kwargs)`` for every method and validates the names."""

from __future__ import annotations

import dataclasses
import inspect
import re

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs import SETUP_IDS
from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.methods import METHOD_KEYWORDS, METHOD_NAMES, make_method
from hri_safety_gym.safety import AVMParams, WithdrawalParams
from hri_safety_gym.wrappers import AVM, GVM, SafetyFilterWrapper, Withdrawal


@pytest.fixture(scope="module")
def base() -> gym.Env:
    return gym.make(SETUP_IDS[1], max_episode_seconds=2.0).unwrapped


def _defaults() -> dict[str, object]:
    """A valid value (the default) of every keyword any method takes."""
    values: dict[str, object] = {}
    for cls in (AVMParams, WithdrawalParams):
        values.update({f.name: f.default for f in dataclasses.fields(cls)})
    for function in (AVM.__init__, GVM.__init__, Withdrawal.__init__):
        for name, p in inspect.signature(function).parameters.items():
            if p.default is not inspect.Parameter.empty:
                values[name] = p.default
    values["points"] = "closest"
    return values


def test_every_method_has_its_keyword_list():
    assert set(METHOD_KEYWORDS) == set(METHOD_NAMES)
    assert all("apply" in names for names in METHOD_KEYWORDS.values())


@pytest.mark.parametrize("method", METHOD_NAMES)
def test_every_method_takes_apply(base, method):
    for apply in (True, False):
        env = make_method(method, base, apply=apply)
        if method == "none":
            assert env is base
        else:
            assert env.get_wrapper_attr("apply") is apply
    with pytest.raises(ParameterError, match="apply must be True or False"):
        make_method(method, base, apply="no")


@pytest.mark.parametrize("method", METHOD_NAMES)
def test_every_accepted_keyword_builds(base, method):
    defaults = _defaults()
    for name in METHOD_KEYWORDS[method]:
        env = make_method(method, base, **{name: defaults[name]})
        assert env.unwrapped is base
    env = make_method(method, base, **{n: defaults[n] for n in METHOD_KEYWORDS[method]})
    assert env.unwrapped is base


@pytest.mark.parametrize("method", METHOD_NAMES)
def test_an_unknown_keyword_names_the_method_and_lists_the_accepted(base, method):
    with pytest.raises(ParameterError) as err:
        make_method(method, base, v_sfae=0.3)
    message = str(err.value)
    assert f"method {method!r}" in message and "'v_sfae'" in message
    for name in METHOD_KEYWORDS[method]:
        assert name in message


@pytest.mark.parametrize("method, key", [("none", "max_state_age"), ("M-3", "points"),
                                         ("M-4", "points"), ("GVM-SI", "metric"),
                                         ("GVM-SI", "v_safe"), ("M-1", "threshold"),
                                         ("M-4+Withdrawal", "points")])
def test_keywords_the_name_fixes_or_that_belong_elsewhere_are_refused(base, method, key):
    expected = re.escape(f"method {method!r} takes no keyword {key!r}")
    with pytest.raises(ParameterError, match=expected):
        make_method(method, base, **{key: 1})


def test_unknown_methods_are_listed(base):
    with pytest.raises(UnknownNameError, match="M-4\\+Withdrawal"):
        make_method("M-5", base)


def test_withdrawal_forwards_avm_keywords_to_avm_and_its_own_to_itself(base):
    env = make_method("M-4+Withdrawal", base, v_safe=0.3, apply=False, max_state_age=0.2,
                      engage_time=0.5, release_distance=0.4)
    assert isinstance(env, Withdrawal) and isinstance(env.env, AVM)
    assert env.engage_time == 0.5 and env.params.release_distance == 0.4
    assert env.env.safety_filter.params.v_safe == 0.3
    assert env.env.apply is False and env.env.max_state_age == 0.2
    with pytest.raises(ParameterError, match="engage_time"):
        make_method("M-4+Withdrawal", base, engage_time=-1.0)


def test_apply_false_computes_without_acting(base):
    for method in METHOD_NAMES:
        env = make_method(method, base, apply=False)
        env.reset(seed=0)
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        if isinstance(env, SafetyFilterWrapper | Withdrawal):
            assert info["filter"]["limited"] is False
