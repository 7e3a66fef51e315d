"""One falsification search: an optimiser's vectors as motions, evaluated generation by
generation (:func:`search`), and what it found (:class:`SearchResult`, :class:`Candidate`).

A candidate that breaks a human limit is not simulated: its robustness is :data:`INVALID_BASE`
plus its violations (:meth:`~hri_safety_gym.envs.human.perturbed.PerturbedMotion.violations`),
so the search is led back into the valid motions. The budget counts every candidate, simulated
or not.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.errors import ParameterError, check_choice, check_range
from hri_safety_gym.evaluation.backends import Backend
from hri_safety_gym.evaluation.falsify.objective import ReplayTask, replay
from hri_safety_gym.evaluation.falsify.optimizers import OPTIMIZERS, make_optimizer
from hri_safety_gym.evaluation.falsify.space import DEFAULT_SECONDS, MotionFactory, SearchSpace

DEFAULT_BUDGET = 300
"""Evaluations (candidate motions) per env and method of the default search."""
N_WORST = 3
"""Worst motions saved per env and method."""
INVALID_BASE = 2.0
"""Robustness of a motion that breaks a human limit, before its violations are added."""


@dataclass
class Candidate:
    """One evaluated vector."""

    evaluation: int
    generation: int
    x: np.ndarray
    robustness: float
    valid: bool
    violation: float
    result: dict[str, Any] = field(default_factory=dict)


@dataclass
class SearchResult:
    """One search (env, method): every candidate in order, the settings, the wall time."""

    env_id: str
    method: str
    method_kwargs: dict[str, Any]
    optimizer: str
    budget: int
    seed: int
    space: SearchSpace
    arm: str
    candidates: list[Candidate]
    wall_time_s: float
    restarts: int = 0

    @property
    def env(self) -> str:
        """Short env name."""
        return self.env_id.split("/")[-1]

    @property
    def best(self) -> Candidate:
        """The candidate of lowest robustness (the first of equals)."""
        return min(self.candidates, key=lambda c: (robustness_key(c.robustness), c.evaluation))

    def worst(self, n: int = N_WORST) -> list[Candidate]:
        """The ``n`` simulated candidates of lowest robustness."""
        simulated = [c for c in self.candidates if c.valid and c.result.get("status") == "ok"]
        return sorted(simulated, key=lambda c: (robustness_key(c.robustness), c.evaluation))[:n]

    def best_so_far(self) -> np.ndarray:
        """Lowest robustness after each evaluation (invalid candidates count as +inf)."""
        values = [c.robustness if c.valid and c.result.get("status") == "ok" else math.inf
                  for c in self.candidates]
        return np.minimum.accumulate(np.array(values, dtype=float))

    @property
    def robot_caused_found(self) -> bool:
        """Some simulated motion led to a robot-caused contact."""
        return any(c.valid and c.result.get("robot_caused_contacts", 0) > 0
                   for c in self.candidates)

    @property
    def first_failure(self) -> int | None:
        """Evaluations (1-based count) until the first robot-caused contact, None without."""
        for c in self.candidates:
            if c.valid and c.result.get("robot_caused_contacts", 0) > 0:
                return c.evaluation + 1
        return None

    @property
    def iso_exceeded_found(self) -> bool:
        """Some simulated motion led to an ISO/TS 15066 transient exceedance."""
        return any(c.valid and c.result.get("iso_transient_exceeded", 0) > 0
                   for c in self.candidates)


def robustness_key(value: float) -> float:
    """A robustness to sort by: NaN (a failed episode) last."""
    return math.inf if value != value else value


def search(env_id: str, method: str, budget: int = DEFAULT_BUDGET, seed: int = 0,
           method_kwargs: dict[str, Any] | None = None, seconds: float = DEFAULT_SECONDS,
           optimizer: str = "cma", pool: Backend | None = None,
           popsize: int | None = None, arm: str | None = None,
           progress: Callable[[str], None] | None = None, controller: str | None = None,
           policy: str | None = None) -> SearchResult:
    """Search ``env_id``'s human motion for the lowest robustness of ``method``.

    Args:
        env_id: an ``HRISafety/*`` id whose scripted human has joint angles (every setup and
            test case).
        method: a method name (``make_method``); ``method_kwargs`` its keywords (e.g. a
            weakened AVM: ``{"d_min": 0.0, "d_max": 0.05}``).
        budget: candidate motions to evaluate (simulated or rejected by the human limits).
        seed: seeds the optimiser and every episode (the setups' target sequence).
        seconds: episode length (s).
        optimizer: "cma" (CMA-ES) or "random".
        pool: the evaluation backend (default: this process).
        popsize: candidates per generation (default: CMA-ES's 4 + 3 ln n).
        arm: the perturbed arm (default:
            :func:`~hri_safety_gym.evaluation.falsify.space.working_arm`).
        progress: called with a line after every generation.
        controller, policy: what drives the robot instead of the scripted policy
            (:class:`~hri_safety_gym.evaluation.falsify.objective.ReplayTask`).

    Raises:
        ParameterError: bad settings, a method keyword the method does not take.
    """
    from hri_safety_gym.methods import make_method

    check_choice("optimizer", optimizer, OPTIMIZERS)
    if not isinstance(budget, int) or budget < 1:
        raise ParameterError(f"budget must be an int >= 1, got {budget!r}")
    check_range("seconds", seconds, 0.0, 60.0, low_open=True)
    method_kwargs = dict(method_kwargs or {})
    probe_env = gym.make(env_id, max_episode_seconds=seconds)
    make_method(method, probe_env, **method_kwargs).close()   # bad names fail before the search
    space = SearchSpace(env_id, seconds, arm)
    factory = MotionFactory(space, seed)
    own = pool is None
    pool = pool or Backend(1)
    if own:
        pool.__enter__()
    start = time.perf_counter()
    vectors = make_optimizer(optimizer, space.size, seed, popsize)
    candidates: list[Candidate] = []
    generation = 0
    try:
        while len(candidates) < budget:
            X = vectors.ask()
            X = X[:budget - len(candidates)]
            tasks: list[ReplayTask] = []
            entries: list[Candidate] = []
            for x in X:
                motion = factory.motion(x)
                violation, _ = factory.violation(motion)
                c = Candidate(len(candidates) + len(entries), generation, x,
                              INVALID_BASE + violation, violation == 0.0, violation)
                entries.append(c)
                if c.valid:
                    tasks.append(ReplayTask(env_id, method, tuple(method_kwargs.items()), seed,
                                            seconds, motion_text=factory.text(motion),
                                            index=c.evaluation, controller=controller,
                                            policy=policy))
            results = {r["index"]: r for r in pool.map(replay, tasks)}
            for c in entries:
                if c.valid:
                    c.result = results[c.evaluation]
                    value = c.result["robustness"]
                    c.robustness = value if value == value else INVALID_BASE  # failed episode
            vectors.tell(X, [c.robustness for c in entries])
            candidates += entries
            if progress is not None:
                best = min(c.robustness for c in candidates)
                progress(f"{env_id.split('/')[-1]} {method}: generation {generation}, "
                         f"{len(candidates)}/{budget} evaluations, best robustness {best:.4g}")
            generation += 1
    finally:
        if own:
            pool.__exit__(None, None, None)
    return SearchResult(env_id, method, method_kwargs, optimizer, budget, seed, space,
                        factory.arm, candidates, time.perf_counter() - start,
                        vectors.restarts)
