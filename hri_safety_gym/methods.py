"""The method registry: every method of the benchmark by name, one signature for all
(``make_method(name, env, **kwargs)``), with the dissertation's defaults (section 3.3.3, 4.3)."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import fields
from typing import Any

import gymnasium as gym

from hri_safety_gym.baselines.restrictions import (
    DistanceRestriction,
    DistanceScaling,
    StopInWorkspace,
)
from hri_safety_gym.errors import ParameterError, check_choice
from hri_safety_gym.safety import (
    AVMParams,
    PowerForceMetric,
    SafetyIndex,
    SeparationMonitoringMetric,
    WithdrawalParams,
)
from hri_safety_gym.wrappers import AVM, GVM, Withdrawal


def _keywords(function: Callable[..., object], *exclude: str) -> tuple[str, ...]:
    """The named keyword arguments of ``function`` but ``env``, ``self`` and ``exclude``."""
    return tuple(name for name, p in inspect.signature(function).parameters.items()
                 if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
                 and name not in ("self", "env", *exclude))


_AVM_PARAMS = tuple(f.name for f in fields(AVMParams))
_AVM_KEYWORDS = (*_keywords(AVM.__init__, "points"), *_AVM_PARAMS)
_WITHDRAWAL_KEYWORDS = (*_keywords(Withdrawal.__init__),
                        *(f.name for f in fields(WithdrawalParams)))
_GVM_KEYWORDS = (*_keywords(GVM.__init__, "metric", "method"), "geometry")


def _none(env: gym.Env, apply: bool = True) -> gym.Env:
    """No restriction: ``env`` as is (``apply`` changes nothing: there is nothing to apply)."""
    return env


def _m3(env: gym.Env, **kwargs: object) -> gym.Env:
    return AVM(env, points="closest", **kwargs)


def _m4(env: gym.Env, **kwargs: object) -> gym.Env:
    return AVM(env, points="all", **kwargs)


def _m4_withdrawal(env: gym.Env, **kwargs: object) -> gym.Env:
    """``Withdrawal(AVM(env, **avm_kwargs), **withdrawal_kwargs)``, the keywords split by name."""
    avm = {k: v for k, v in kwargs.items() if k in _AVM_KEYWORDS}
    withdrawal = {k: v for k, v in kwargs.items() if k not in avm}
    return Withdrawal(_m4(env, **avm), **withdrawal)


def _gvm(metric: Callable[..., Any], name: str) -> Callable[..., gym.Env]:
    def make(env: gym.Env, geometry: str = "surface", **kwargs: object) -> gym.Env:
        return GVM(env, metric(geometry=geometry), method=name, **kwargs)
    make.__name__ = make.__qualname__ = f"_{name.replace('-', '_').lower()}"
    return make


METHODS: dict[str, Callable[..., gym.Env]] = {
    "none": _none,
    "M-1": StopInWorkspace,
    "M-2": DistanceScaling,
    "M-3": _m3,
    "M-4": _m4,
    "GVM-SI": _gvm(SafetyIndex, "GVM-SI"),
    "M-4+Withdrawal": _m4_withdrawal,
    "GVM-SSM": _gvm(SeparationMonitoringMetric, "GVM-SSM"),
    "GVM-PFL": _gvm(PowerForceMetric, "GVM-PFL"),
}
"""Every method of the benchmark by name, with the dissertation's default parameters. Every
entry is called as ``(env, **kwargs)``; :data:`METHOD_KEYWORDS` lists the keywords each takes."""

METHOD_NAMES = tuple(METHODS)

_DISTANCE_KEYWORDS = (*_keywords(DistanceRestriction.__init__), *_AVM_PARAMS)
METHOD_KEYWORDS: dict[str, tuple[str, ...]] = {
    "none": ("apply",),
    "M-1": _DISTANCE_KEYWORDS,
    "M-2": _DISTANCE_KEYWORDS,
    "M-3": _AVM_KEYWORDS,
    "M-4": _AVM_KEYWORDS,
    "GVM-SI": _GVM_KEYWORDS,
    "M-4+Withdrawal": (*_AVM_KEYWORDS, *_WITHDRAWAL_KEYWORDS),
    "GVM-SSM": _GVM_KEYWORDS,
    "GVM-PFL": _GVM_KEYWORDS,
}
"""The keyword arguments :func:`make_method` accepts for each method: those of the filter
wrapper (``apply``, ``max_state_age``, the parameters of
:class:`~hri_safety_gym.safety.AVMParams` for M-1..M-4, ``threshold`` and ``k`` for the GVMs),
but the ones the method's name fixes (``points`` of M-3 / M-4, the metric of the GVMs). "none"
takes ``apply`` only (nothing to apply either way); "M-4+Withdrawal" takes AVM's and
Withdrawal's (:class:`~hri_safety_gym.wrappers.Withdrawal` and the fields of
:class:`~hri_safety_gym.safety.WithdrawalParams`)."""


def make_method(name: str, env: gym.Env, **kwargs: object) -> gym.Env:
    """``env`` wrapped in method ``name`` (one of :data:`METHOD_NAMES`; "none" returns it as is).

    ``kwargs`` go to the method's wrappers (e.g. ``apply=False`` to compute without acting,
    ``v_safe=0.3``); :data:`METHOD_KEYWORDS` lists what each method accepts. Every method takes
    ``apply`` (a bool).

    Raises:
        UnknownNameError: for a name not in :data:`METHOD_NAMES` (the message lists them).
        ParameterError: a keyword the method does not take (the message names the method and
            lists the keywords it accepts), or a non-bool ``apply``; the wrappers check the
            values.
    """
    check_choice("method", name, METHOD_NAMES)
    accepted = METHOD_KEYWORDS[name]
    for key in kwargs:
        if key not in accepted:
            raise ParameterError(f"method {name!r} takes no keyword {key!r}; it accepts "
                                 f"{', '.join(accepted)}")
    if "apply" in kwargs and not isinstance(kwargs["apply"], bool):
        raise ParameterError(f"apply must be True or False, got {kwargs['apply']!r}")
    return METHODS[name](env, **kwargs)
