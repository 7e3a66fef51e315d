"""The frozen benchmark protocols: which envs, humans, seeds, episode lengths and search budget
``hri-safety-gym benchmark`` runs a method through (data only; :mod:`~hri_safety_gym.evaluation.
benchmark` runs them).

A protocol is named and never edited: a change of any setting is a new name, so a scorecard row
recorded by ``v1`` stays comparable with every other ``v1`` row. The env ids carry their
version.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from hri_safety_gym.errors import ParameterError, UnknownNameError, check_range


def _setups(*numbers: int) -> tuple[str, ...]:
    return tuple(f"HRISafety/Setup{i}-v3" for i in numbers)


def _cases(*numbers: int) -> tuple[str, ...]:
    return tuple(f"HRISafety/TC{i}-v3" for i in numbers)


@dataclass(frozen=True)
class Protocol:
    """One frozen benchmark protocol (SI units).

    Attributes:
        name: the protocol's name (``v1``, ``v1-quick``).
        scripted_setups: setup ids run with the scripted human, one episode each (it is
            deterministic).
        stochastic_setups: setup ids run with the stochastic human (its default irruption
            rate), ``stochastic_episodes`` seeds each.
        stochastic_episodes: seeds per stochastic setup (``seed``, ``seed + 1``, ...).
        test_cases: test-case ids (their own scripted humans and lengths).
        episode_seconds: the setups' time limit (s): a method slower than that is cut there
            and its completion time is the limit.
        stress_setups: setup ids of the stress run (a stochastic human reaching in at
            ``stress_rates`` per minute), ``stress_episodes`` seeds of ``stress_seconds`` s each.
        falsify_envs: env ids whose human motion is searched (CMA-ES, ``falsify_budget``
            candidate motions each, episodes of ``falsify_seconds`` s).
        seed: the first seed of every part.
    """

    name: str
    scripted_setups: tuple[str, ...]
    stochastic_setups: tuple[str, ...]
    stochastic_episodes: int
    test_cases: tuple[str, ...]
    episode_seconds: float
    stress_setups: tuple[str, ...]
    stress_rates: tuple[float, ...]
    stress_episodes: int
    stress_seconds: float
    falsify_envs: tuple[str, ...]
    falsify_budget: int
    falsify_seconds: float
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise ParameterError(f"name must be a non-empty str, got {self.name!r}")
        for name in ("stochastic_episodes", "stress_episodes", "falsify_budget"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ParameterError(f"{name} must be an int >= 1, got {value!r}")
        for name in ("episode_seconds", "stress_seconds", "falsify_seconds"):
            check_range(name, getattr(self, name), 0.0, 400.0, low_open=True)
        for rate in self.stress_rates:
            check_range("stress_rates", rate, 0.0, math.inf, high_open=True)
        if not (self.scripted_setups or self.stochastic_setups):
            raise ParameterError("a protocol needs scripted_setups or stochastic_setups (the "
                                 "completion time is measured there)")

    def settings(self) -> dict[str, Any]:
        """The protocol as plain data (lists for tuples), as the shipped rows record it."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


V1 = Protocol(
    name="v1",
    scripted_setups=_setups(1, 2, 3, 4, 5, 6, 7, 8),
    stochastic_setups=_setups(1, 2, 3, 4, 5, 6, 7, 8),
    stochastic_episodes=3,
    test_cases=_cases(1, 2, 3, 4, 5, 6),
    episode_seconds=120.0,
    stress_setups=_setups(1, 2, 4, 6),
    stress_rates=(10.0, 30.0, 60.0),
    stress_episodes=2,
    stress_seconds=20.0,
    falsify_envs=(*_cases(1, 5), *_setups(1, 2)),
    falsify_budget=60,
    falsify_seconds=4.0,
)
"""The full protocol: every setup with the scripted human and 3 seeds of the stochastic one
(120 s limit), every test case, the stress run's setups at 10, 30 and 60 irruptions per minute
(2 seeds of 20 s) and a 60-motion falsification of TC-1, TC-5, setups 1 and 2 (4 s episodes)."""

V1_QUICK = Protocol(
    name="v1-quick",
    scripted_setups=_setups(1, 2, 6),
    stochastic_setups=_setups(1, 6),
    stochastic_episodes=1,
    test_cases=_cases(1, 2, 3, 4, 5, 6),
    episode_seconds=90.0,
    stress_setups=_setups(1, 6),
    stress_rates=(30.0,),
    stress_episodes=1,
    stress_seconds=10.0,
    falsify_envs=_cases(1),
    falsify_budget=12,
    falsify_seconds=4.0,
)
"""The quick protocol (``--quick``): setups 1, 2 and 6 scripted, 1 and 6 stochastic (one seed,
90 s limit), every test case, a 10 s stress episode at 30 irruptions per minute in setups 1 and
6, and a 12-motion falsification of TC-1."""

PROTOCOLS: dict[str, Protocol] = {p.name: p for p in (V1, V1_QUICK)}
"""The protocols by name."""


def get_protocol(name: str) -> Protocol:
    """The protocol called ``name``.

    Raises:
        UnknownNameError: an unknown name (the message lists the protocols).
    """
    if name not in PROTOCOLS:
        raise UnknownNameError("benchmark protocol", name, tuple(PROTOCOLS))
    return PROTOCOLS[name]
