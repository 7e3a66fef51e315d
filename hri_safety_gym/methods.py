"""The method registry: every method by its spec, one signature for all
(``make_method(spec, env, **kwargs)``); the built-in methods with the dissertation's defaults
(section 3.3.3, 4.3).

A method spec is one of, in this order of precedence:

- a built-in name (:data:`METHOD_NAMES`, e.g. ``"M-4"``);
- a name given to :func:`register_method` in this process;
- the name of an entry point of the group :data:`ENTRY_POINT_GROUP` (``hri_safety_gym.methods``)
  of an installed distribution, e.g. in its ``pyproject.toml``::

      [project.entry-points."hri_safety_gym.methods"]
      half = "my_filters:Half"

- ``package.module:attribute`` (:func:`hri_safety_gym.specs.import_spec`: the current directory
  is importable).

What a registered name, an entry point or a spec names is a
:class:`~hri_safety_gym.safety.SafetyFilter` subclass (built with the method's keywords) or
instance, which :class:`~hri_safety_gym.wrappers.SafetyFilterWrapper` puts in the loop with the
spec as ``info["filter"]["method"]``, or a factory ``(env, **kwargs) -> env``. Commands that run
episodes in worker processes keep the spec string in their tasks and resolve it in the worker.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields
from importlib.metadata import EntryPoint, entry_points
from typing import Any

import gymnasium as gym

from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.safety import (
    AVMParams,
    PowerForceMetric,
    SafetyFilter,
    SafetyIndex,
    SeparationMonitoringMetric,
    WithdrawalParams,
)
from hri_safety_gym.specs import SPEC_FORM, import_spec, is_spec
from hri_safety_gym.wrappers import (
    AVM,
    DEFAULT_MAX_STATE_AGE,
    GVM,
    DistanceRestriction,
    DistanceScaling,
    SafetyFilterWrapper,
    StopInWorkspace,
    Withdrawal,
)

ENTRY_POINT_GROUP = "hri_safety_gym.methods"
"""The entry point group whose names are method specs (see the module docstring)."""

WRAPPER_KEYWORDS = ("max_state_age", "apply")
"""The keywords of a filter's method that go to its
:class:`~hri_safety_gym.wrappers.SafetyFilterWrapper` (the others build the filter class)."""


def _keywords(function: Callable[..., object], *exclude: str, skip: int = 1
              ) -> tuple[str, ...]:
    """The named keyword arguments of ``function`` (a function or a class) after its first
    ``skip`` parameters (the env), but ``exclude``."""
    params = list(inspect.signature(function).parameters.values())[skip:]
    return tuple(p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
                 and p.name not in exclude)


def _open_keywords(function: Callable[..., object], skip: int) -> tuple[str, ...] | None:
    """:func:`_keywords` of a user's callable, None when it takes ``**kwargs`` or has no
    signature to read (it checks its keywords itself)."""
    try:
        params = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return _keywords(function, skip=skip)


_AVM_PARAMS = tuple(f.name for f in fields(AVMParams))
_AVM_KEYWORDS = (*_keywords(AVM, "points"), *_AVM_PARAMS)
_WITHDRAWAL_KEYWORDS = (*_keywords(Withdrawal), *(f.name for f in fields(WithdrawalParams)))
_GVM_KEYWORDS = (*_keywords(GVM, "metric", "method"), "geometry")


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
"""The built-in methods of the benchmark by name, with the dissertation's default parameters.
Every entry is called as ``(env, **kwargs)``; :data:`METHOD_KEYWORDS` lists the keywords each
takes."""

METHOD_NAMES = tuple(METHODS)
"""The built-in method names; :func:`method_names` adds the registered ones and the entry
points."""

_DISTANCE_KEYWORDS = (*_keywords(DistanceRestriction), *_AVM_PARAMS)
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


@dataclass(frozen=True)
class Method:
    """A method spec resolved: what :func:`make_method` calls.

    Attributes:
        name: the spec (the method's name in the results).
        factory: ``(env, **kwargs) -> env``.
        keywords: the keyword arguments it accepts; None when any (its factory checks them).
        source: where the name was found: "built-in", "registered", "entry point
            <module:attribute>" or "spec".
    """

    name: str
    factory: Callable[..., gym.Env]
    keywords: tuple[str, ...] | None
    source: str


_REGISTERED: dict[str, Method] = {}
"""The methods of :func:`register_method` in this process."""


def _filter_method(name: str, safety_filter: type[SafetyFilter] | SafetyFilter
                   ) -> Callable[..., gym.Env]:
    """The factory of a filter's method: ``SafetyFilterWrapper(env, filter, method=name)``,
    a filter class built from the keywords that are not :data:`WRAPPER_KEYWORDS`."""
    def make(env: gym.Env, max_state_age: float = DEFAULT_MAX_STATE_AGE, apply: bool = True,
             **filter_kwargs: Any) -> gym.Env:
        built = (safety_filter(**filter_kwargs) if isinstance(safety_filter, type)
                 else safety_filter)
        return SafetyFilterWrapper(env, built, method=name, max_state_age=max_state_age,
                                   apply=apply)
    return make


def _as_method(name: str, value: Any, source: str,
               keywords: Iterable[str] | None = None) -> Method:
    """The :class:`Method` of a user's object (a filter class or instance, or a factory);
    ``keywords`` (a filter's own, besides :data:`WRAPPER_KEYWORDS`; a factory's all) default to
    its signature's.

    Raises:
        ParameterError: ``value`` is none of these, or an abstract filter class.
    """
    given = None if keywords is None else tuple(keywords)
    if isinstance(value, type) and issubclass(value, SafetyFilter):
        if inspect.isabstract(value):
            raise ParameterError(f"method {name!r} ({source}): {value.__name__} does not "
                                 "implement compute_scale(state, qdot, dt)")
        own = _open_keywords(value, skip=0) if given is None else given
        return Method(name, _filter_method(name, value),
                      None if own is None else (*WRAPPER_KEYWORDS, *own), source)
    if isinstance(value, SafetyFilter):
        return Method(name, _filter_method(name, value), WRAPPER_KEYWORDS, source)
    if callable(value):
        return Method(name, value, _open_keywords(value, skip=1) if given is None else given,
                      source)
    raise ParameterError(f"method {name!r} ({source}) is a {type(value).__name__}; a method "
                         "is a SafetyFilter subclass or instance, or a factory "
                         "(env, **kwargs) -> env")


def register_method(name: str, factory: Callable[..., gym.Env] | type[SafetyFilter]
                    | SafetyFilter, keywords: Iterable[str] | None = None) -> None:
    """Make ``name`` a method spec of :func:`make_method` and so of every command run in this
    process (registering a name again replaces it).

    Worker processes know the name when they are forked from this one (the local pool on
    Linux up to Python 3.13); for others (spawned workers, Ray) give an entry point of
    :data:`ENTRY_POINT_GROUP` or a ``package.module:attribute`` spec, which every process
    resolves for itself.

    Args:
        name: the method's name (not a built-in one; no ``:``, ``,`` or spaces).
        factory: a factory ``(env, **kwargs) -> env``, or a
            :class:`~hri_safety_gym.safety.SafetyFilter` subclass or instance, put in the loop by
            :class:`~hri_safety_gym.wrappers.SafetyFilterWrapper` with ``name`` as its method.
        keywords: the keyword arguments it accepts (``make_method`` refuses others, listing
            these); a filter's method takes :data:`WRAPPER_KEYWORDS` besides. None: those of
            its signature (any, when it takes ``**kwargs``).

    Raises:
        ParameterError: a bad or built-in name, or a ``factory`` that is none of these.
    """
    if not isinstance(name, str) or not name or any(c in name for c in ":, "):
        raise ParameterError(f"register_method: name must be a non-empty str without ':', "
                             f"',' or spaces, got {name!r}")
    if name in METHODS:
        raise ParameterError(f"register_method: {name!r} is a built-in method "
                             f"({', '.join(METHOD_NAMES)}); choose another name")
    _REGISTERED[name] = _as_method(name, factory, "registered", keywords)


def _entry_points() -> tuple[EntryPoint, ...]:
    """The entry points of :data:`ENTRY_POINT_GROUP` of the installed distributions."""
    return tuple(entry_points(group=ENTRY_POINT_GROUP))


def method_names() -> tuple[str, ...]:
    """Every method name known in this process: the built-in ones, the registered ones, the
    entry points' (besides them, any ``package.module:attribute`` spec)."""
    return tuple(dict.fromkeys((*METHOD_NAMES, *_REGISTERED,
                                *(ep.name for ep in _entry_points()))))


def resolve_method(spec: str) -> Method:
    """The method ``spec`` names (see the module docstring for the forms and their order),
    imported now: a bad spec fails here, before an env is made.

    Raises:
        UnknownNameError: a name that is none of them (the message lists the known names,
            how else a method is given, and the closest name).
        ParameterError: a spec or an entry point that cannot be imported, or that names an
            object that is not a method.
    """
    if not isinstance(spec, str):
        raise ParameterError(f"a method must be given by its name or spec (a str), got "
                             f"{type(spec).__name__}")
    if spec in METHODS:
        return Method(spec, METHODS[spec], METHOD_KEYWORDS[spec], "built-in")
    if spec in _REGISTERED:
        return _REGISTERED[spec]
    for entry in _entry_points():
        if entry.name == spec:
            try:
                value = entry.load()
            except (ImportError, AttributeError) as err:
                raise ParameterError(f"method {spec!r}: cannot load its entry point "
                                     f"{entry.value!r} ({err})") from None
            return _as_method(spec, value, f"entry point {entry.value}")
    if is_spec(spec):
        return _as_method(spec, import_spec(spec, "method"), "spec")
    raise UnknownNameError("method", spec, method_names(),
                           hint=f"or a {SPEC_FORM!r} spec of a filter or a factory")


def make_method(spec: str, env: gym.Env, **kwargs: object) -> gym.Env:
    """``env`` wrapped in the method ``spec`` names (:func:`resolve_method`; "none" returns it
    as is).

    ``kwargs`` go to the method's wrappers (e.g. ``apply=False`` to compute without acting,
    ``v_safe=0.3``); :data:`METHOD_KEYWORDS` lists what each built-in method accepts. Every
    built-in method and every filter's method takes ``apply`` (a bool).

    Raises:
        UnknownNameError: a name that no method has (the message lists them).
        ParameterError: a spec that cannot be imported; a keyword the method does not take
            (the message names the method and lists the keywords it accepts); a non-bool
            ``apply``; a factory that returns no env. The wrappers check the values.
    """
    method = resolve_method(spec)
    if method.keywords is not None:
        for key in kwargs:
            if key not in method.keywords:
                raise ParameterError(f"method {spec!r} takes no keyword {key!r}; it accepts "
                                     f"{', '.join(method.keywords) or 'none'}")
    if "apply" in kwargs and not isinstance(kwargs["apply"], bool):
        raise ParameterError(f"apply must be True or False, got {kwargs['apply']!r}")
    wrapped = method.factory(env, **kwargs)
    if not isinstance(wrapped, gym.Env):
        raise ParameterError(f"method {spec!r} ({method.source}) returned a "
                             f"{type(wrapped).__name__}, not a gymnasium.Env")
    return wrapped
