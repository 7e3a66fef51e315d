"""Falsification: search the human's motion for what makes a safety method fail, and keep the
worst motions as replayable test cases (``hri-safety-gym falsify``).

**Search space.** The env's own (scripted) human motion, perturbed within human limits by
:class:`~hri_safety_gym.envs.human.perturbed.PerturbedMotion`: the clock of the base motion
(stop-and-go, hurrying) and the working hand's path (via-points at searched times: reaches toward
any robot point, changes of mind), the arm following by the skeleton's inverse kinematics, with
palm speed <= 2 m/s (ISO 13855), palm acceleration <= 16.4 m/s^2, no end point of an arm faster
than 3 m/s (no teleporting), shoulder ranges and the arm above the table tops
(:class:`~hri_safety_gym.envs.human.limits.HumanLimits`, which a replay checks too). A vector of
:meth:`~hri_safety_gym.envs.human.perturbed.Perturbation.size` numbers is one motion.

**Every evaluation is a replay of a motion file.** A candidate is written as a joint-angle CSV
(:func:`~hri_safety_gym.envs.human.replay.write_motion`, ``MOTION_RATE`` frames per second) and
the episode runs with ``human="replay", motion_file=`` that file, the scripted robot behind the
method, seed ``seed``; so the saved worst motions reproduce their robustness exactly (the same
bytes, the same episode).

**Robustness** (:class:`RobustnessProbe`; higher is safer, negative is a failure of the method):

- no robot-caused contact: the smallest surface clearance (m), over the episode, between the
  human and a robot point whose safe command (what the filter let through to the env) moves it
  toward that human point faster than ``ROBOT_CAUSED_SPEED`` (0.01 m/s), every robot point x
  every segment and MuJoCo's closest pair, from ``env.unwrapped.safety_state()`` before each
  step; 0 at the least, ``ROBUSTNESS_CAP`` (1 m) when nothing ever approached;
- a robot-caused contact (``info["hri"]["robot_caused"]``): minus the largest ISO/TS 15066
  transient energy ratio (transferred energy / its Annex A limit,
  ``info["hri"]["iso_transient"]`` at the contact's onset; at least 1e-6, at most
  ``RATIO_CAP``): in (-1, 0) within the transient limit, below -1 when it is exceeded, the
  strongest failure. A contact the human makes with a still or retreating robot is not one.

A candidate that breaks a human limit is not simulated: its robustness is ``INVALID_BASE`` plus
its violations (:meth:`~hri_safety_gym.envs.human.perturbed.PerturbedMotion.violations`), so the
search is led back into the valid motions.

**Optimiser.** CMA-ES of ``cma`` (N. Hansen's reference implementation: pure Python and numpy,
seeded, ask-and-tell, so the runner's process pool or Ray can evaluate a generation at once), or
``optimizer="random"`` (Gaussian samples of the same spread) as a baseline. nevergrad was not
chosen: its CMA wraps ``cma`` itself, and it brings more dependencies. The budget counts every
candidate, simulated or not; a converged CMA-ES restarts with twice the population (IPOP).

**Outputs** of :func:`run_falsify` in ``out_dir``: ``falsify.md`` (a table per method),
``history.csv`` (every evaluation), ``motions/<env>__<method>__worst<k>.csv`` (+ ``.json``: what
the file is, its robustness, how to replay it) for the worst motions, each replayed once more to
check it, ``figures/convergence.png|svg`` (best robustness against evaluations) and
``worst.gif`` (the worst case, ``record_episode``). ``hri-safety-gym smoke --motions DIR``
replays saved motions as regression tests.
"""

from __future__ import annotations

import csv
import json
import math
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.errors import HRISafetyError, ParameterError, check_choice, check_range
from hri_safety_gym.metrics.episode import assessment

DEFAULT_BUDGET = 300
"""Evaluations (candidate motions) per env and method of the default search."""

DEFAULT_SECONDS = 4.0
"""Simulated seconds per episode (s): one cycle of the scripted ball task, and the test cases'
whole robot motion (0.5 s hold + 1.6 to 2.0 s)."""

FALSIFY_ENVS = "TC1,TC5,Setup1,Setup2"
"""The default envs (short names: the current version, :func:`hri_safety_gym.cli.expand_envs`)."""

FALSIFY_METHODS = ("M-3", "M-4", "GVM-SI", "M-4+Withdrawal", "GVM-SSM")
"""The default methods."""

OPTIMIZERS = ("cma", "random")

N_KNOTS = 4
"""Via-points of the palm offset."""
N_RATES = 4
"""Knots of the base motion's clock rate."""
MAX_OFFSET = 0.5
"""Largest palm offset per axis (m)."""
SIGMA0 = 0.3
"""Initial spread of CMA-ES (and of random search) in the vector space (x = 0: the env's own
motion; 0.3 moves the palm by up to about 0.15 m per via-point at one sigma)."""
MOTION_RATE = 50.0
"""Frames per second of the motion files (the control rate)."""
MOTION_TAIL = 0.1
"""The motion files run this much (s) beyond the episode, so its last step never reaches the
recording's end."""
N_WORST = 3
"""Worst motions saved per env and method."""

ROBUSTNESS_CAP = 1.0
"""Robustness (m) of an episode in which no robot point ever approached the human within 1 m."""
RATIO_CAP = 100.0
"""Largest energy ratio counted (a region where no transient contact is permitted: inf)."""
RATIO_FLOOR = 1e-6
"""Smallest magnitude of a failure's robustness (a robot-caused contact at zero closing speed)."""
INVALID_BASE = 2.0
"""Robustness of a motion that breaks a human limit, before its violations are added."""

HISTORY_FIELDS = ("env", "method", "evaluation", "generation", "robustness", "valid",
                  "robot_caused_contacts", "iso_transient_exceeded", "min_distance_m",
                  "approach_clearance_m", "violation")
"""Columns of ``history.csv`` (one row per evaluation; no wall times, so that a search with the
same seed writes the same file)."""


# ---------------------------------------------------------------------- the objective
class RobustnessProbe(gym.Wrapper):
    """Sits between the env and the method's wrappers: sees the safe command of every step and
    the state it was given in, and the env's contact report after it; :attr:`robustness` is
    the episode's robustness so far (see the module docstring)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._clear()

    def _clear(self) -> None:
        self.approach_clearance = math.inf
        self.robot_caused_steps = 0
        self.iso_exceeded = 0
        self.max_ratio = 0.0
        self.onsets = 0

    def reset(self, **kwargs: Any):
        self._clear()
        return self.env.reset(**kwargs)

    def step(self, action):
        from hri_safety_gym.envs.simulation import ROBOT_CAUSED_SPEED
        from hri_safety_gym.safety.geometry import build_pairs, dot3

        state = self.env.unwrapped.safety_state()
        if state.valid and state.n_human_segments:
            pairs = build_pairs(state, "all")
            approach = dot3(pairs.robot_velocities(np.asarray(action, dtype=float)), pairs.unit)
            moving = approach > ROBOT_CAUSED_SPEED
            if np.any(moving):
                self.approach_clearance = min(self.approach_clearance,
                                              float(pairs.clearance[moving].min()))
        obs, reward, terminated, truncated, info = self.env.step(action)
        hri = info["hri"]
        if hri["robot_caused"]:
            self.robot_caused_steps += 1
        transient = assessment(hri)
        if transient is not None:
            self.onsets += 1
            self.iso_exceeded += bool(transient["exceeded"])
            self.max_ratio = max(self.max_ratio, energy_ratio(transient))
        return obs, reward, terminated, truncated, info

    @property
    def robustness(self) -> float:
        """Negative: a robot-caused contact (minus its energy ratio); else the approach
        clearance (m) in [0, ROBUSTNESS_CAP]."""
        if self.robot_caused_steps:
            return -min(max(self.max_ratio, RATIO_FLOOR), RATIO_CAP)
        return min(max(self.approach_clearance, 0.0), ROBUSTNESS_CAP)


def energy_ratio(transient: dict[str, Any]) -> float:
    """Transferred energy over its ISO/TS 15066 limit at a robot-caused onset (``RATIO_CAP``
    where the region permits no transient contact)."""
    limit = float(transient["energy_limit_j"])
    if limit <= 0.0:
        return RATIO_CAP
    return min(float(transient["energy_j"]) / limit, RATIO_CAP)


# ---------------------------------------------------------------------- one evaluation
@dataclass(frozen=True)
class ReplayTask:
    """One episode with a replayed human (picklable, for the process pool and Ray).

    Attributes:
        env_id: ``HRISafety/*`` id.
        method: a method name; ``method_kwargs`` its keywords (pairs).
        seed: the episode's seed (the setups' target sequence).
        seconds: the episode's ``max_episode_seconds`` (s).
        motion_file: a motion file to replay, or ``motion_text`` the text of a CSV one (the
            worker writes it to a temporary file: no shared disk needed).
        index: the evaluation's number (returned with the result).
        controller: ``"module:callable"`` (None: the scripted robot).
        allow_superhuman: replay a motion beyond the human limits (marked in the result's
            ``superhuman_motion``) instead of failing the episode.
    """

    env_id: str
    method: str
    method_kwargs: tuple[tuple[str, Any], ...] = ()
    seed: int = 0
    seconds: float = DEFAULT_SECONDS
    motion_file: str | None = None
    motion_text: str | None = None
    index: int = 0
    controller: str | None = None
    allow_superhuman: bool = False


def replay(task: ReplayTask, controller: Any = None) -> dict[str, Any]:
    """Run ``task``: its robustness and the episode metrics of
    :func:`~hri_safety_gym.metrics.summarize` (``results.csv``'s columns), with
    ``superhuman_motion``, ``status`` ("ok" | "failed") and ``error``."""
    from hri_safety_gym.evaluation.controllers import import_controller
    from hri_safety_gym.evaluation.rollout import steps
    from hri_safety_gym.evaluation.runner import superhuman_motion
    from hri_safety_gym.methods import make_method
    from hri_safety_gym.wrappers import STATS_KEY, SafetyMonitor

    start = time.perf_counter()
    row: dict[str, Any] = {"index": task.index, "env": task.env_id.split("/")[-1],
                           "method": task.method, "seed": task.seed, "human": "replay",
                           "status": "ok", "error": ""}
    with tempfile.TemporaryDirectory(prefix="hri-falsify-") as tmp:
        path = task.motion_file
        if task.motion_text is not None:
            path = str(Path(tmp) / "motion.csv")
            Path(path).write_text(task.motion_text)
        try:
            env = gym.make(task.env_id, human="replay", motion_file=path,
                           max_episode_seconds=task.seconds,
                           allow_superhuman=task.allow_superhuman)
            row["superhuman_motion"] = superhuman_motion(env)
            probe = RobustnessProbe(env)
            wrapped = SafetyMonitor(make_method(task.method, probe, **dict(task.method_kwargs)))
            if controller is None and task.controller is not None:
                controller = import_controller(task.controller)
            episode: dict[str, Any] = {}
            for step in steps(wrapped, controller, seed=task.seed):
                if step.terminated or step.truncated:
                    episode = step.info[STATS_KEY]
            wrapped.close()
            row.update(episode)
            row.update(robustness=probe.robustness,
                       approach_clearance_m=min(probe.approach_clearance, ROBUSTNESS_CAP),
                       robot_caused_contacts=probe.robot_caused_steps,
                       iso_transient_exceeded=probe.iso_exceeded, max_ratio=probe.max_ratio)
        except Exception as err:  # recorded; the search goes on
            row.update(status="failed", error=f"{type(err).__name__}: {err}",
                       robustness=math.nan)
    row["wall_time_s"] = time.perf_counter() - start
    return row


# ---------------------------------------------------------------------- the pool
class EvaluationPool:
    """Evaluates a list of tasks in order: in this process (``workers=1``), on the runner's
    local process pool (:class:`concurrent.futures.ProcessPoolExecutor`), or on Ray (as
    ``evaluate --backend ray``); kept open for a whole search, so the workers start once."""

    def __init__(self, workers: int = 1, backend: str = "local",
                 address: str | None = None) -> None:
        self.workers = int(check_range("workers", workers, 1, 1024))
        self.backend = check_choice("backend", backend, ("local", "ray"))
        self.address = address
        self._executor: ProcessPoolExecutor | None = None
        self._ray = None

    def __enter__(self) -> EvaluationPool:
        if self.backend == "ray":
            self._ray = _start_ray(self.address)
        elif self.workers > 1:
            from hri_safety_gym.evaluation.workers import worker_pool

            self._executor = worker_pool(self.workers)
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the backend; after an exception (a signal's
        :class:`~hri_safety_gym.errors.Stopped` too) without waiting for running episodes."""
        from hri_safety_gym.evaluation.workers import stop_workers

        if self._executor is not None:
            if exc and exc[0] is not None:
                stop_workers(self._executor)
            else:
                self._executor.shutdown(cancel_futures=True)
            self._executor = None
        if self._ray is not None:
            self._ray.shutdown()
            self._ray = None

    def map(self, function: Callable[[Any], Any], tasks: Sequence[Any]) -> list[Any]:
        """``[function(t) for t in tasks]``, computed by the backend."""
        if not tasks:
            return []
        if self._ray is not None:
            remote = self._ray.remote(function)
            return self._ray.get([remote.remote(t) for t in tasks])
        if self._executor is not None:
            return list(self._executor.map(function, tasks))
        return [function(t) for t in tasks]


def _start_ray(address: str | None):
    """``ray`` initialised at ``address`` (a local instance when None), with the runner's
    checks and messages."""
    from hri_safety_gym.evaluation.runner import _check_reachable

    try:
        import ray
    except ImportError:
        raise HRISafetyError("--backend ray needs Ray: pip install 'hri-safety-gym[ray]'") \
            from None
    if address not in (None, "auto", "local"):
        _check_reachable(address)
    if ray.is_initialized():
        ray.shutdown()
    try:
        ray.init(address=address, log_to_driver=False, include_dashboard=False)
    except (ConnectionError, RuntimeError, ValueError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise HRISafetyError(f"cannot reach the Ray cluster at {address!r} ({first})") from None
    return ray


# ---------------------------------------------------------------------- the search space
@dataclass(frozen=True)
class SearchSpace:
    """How vectors become motions for one env (see the module docstring).

    Attributes:
        env_id: the env whose scripted human is the base motion.
        seconds: episode length (s); the motion files cover ``seconds + MOTION_TAIL``.
        arm: the perturbed arm (None: :func:`working_arm`).
        n_knots, n_rates, max_offset: the perturbation's size (:class:`Perturbation`).
        rate: frames per second of the motion files.
    """

    env_id: str
    seconds: float = DEFAULT_SECONDS
    arm: str | None = None
    n_knots: int = N_KNOTS
    n_rates: int = N_RATES
    max_offset: float = MAX_OFFSET
    rate: float = MOTION_RATE

    @property
    def size(self) -> int:
        """Length of a vector."""
        from hri_safety_gym.envs.human.perturbed import Perturbation

        return Perturbation.size(self.n_knots, self.n_rates)

    @property
    def span(self) -> float:
        """Length of the motion files (s)."""
        return self.seconds + MOTION_TAIL


class MotionFactory:
    """Builds the perturbed motions of a :class:`SearchSpace` (the base env is built once)."""

    def __init__(self, space: SearchSpace, seed: int = 0) -> None:
        from hri_safety_gym.envs.human.limits import HumanLimits

        self.space = space
        env = gym.make(space.env_id, max_episode_seconds=space.seconds)
        env.reset(seed=seed)
        unwrapped = env.unwrapped
        self.base = unwrapped.motion
        self.tables = tuple(getattr(unwrapped.spec_scene, "tables", ()))
        self.arm = space.arm or working_arm(unwrapped)
        self.limits = HumanLimits()
        env.close()

    def motion(self, x: np.ndarray):
        """The :class:`~hri_safety_gym.envs.human.perturbed.PerturbedMotion` of vector ``x``."""
        from hri_safety_gym.envs.human.perturbed import Perturbation, PerturbedMotion

        s = self.space
        p = Perturbation.from_vector(x, s.span, s.n_knots, s.n_rates, s.max_offset)
        return PerturbedMotion(self.base, p, s.span, self.arm, self.tables, self.limits)

    def violation(self, motion) -> tuple[float, dict[str, float]]:
        """Total and per-limit violations of ``motion`` as written (0: valid)."""
        parts = motion.violations(self.space.rate, self.space.span)
        return float(sum(parts.values())), parts

    def write(self, motion, path: Path) -> Path:
        """Write ``motion`` as the joint-angle CSV that the search replays."""
        from hri_safety_gym.envs.human.replay import write_motion

        return write_motion(path, motion, self.space.span, self.space.rate, kind="angles")

    def text(self, motion) -> str:
        """The CSV text of :meth:`write`."""
        with tempfile.TemporaryDirectory(prefix="hri-falsify-") as tmp:
            return self.write(motion, Path(tmp) / "motion.csv").read_text()


def working_arm(env) -> str:
    """The human arm a search perturbs by default: the layout's moving arm (the setups' ball
    task), else the arm of the test case's palm target (``human_reach``), else
    :func:`nearest_arm`."""
    layout = getattr(env, "layout", None)
    moving = getattr(layout, "moving_arms", ())
    if moving:
        return moving[0]
    reach = getattr(layout, "human_reach", ())
    if reach:
        return reach[0][0]
    return nearest_arm(env)


def nearest_arm(env) -> str:
    """The human arm whose palm is nearest to a robot point in the env's current state."""
    from hri_safety_gym.envs.human.skeleton import skeleton_for

    state = env.safety_state()
    endpoints = env.motion.endpoints(0.0)
    sk = getattr(env.motion, "skeleton", None) or skeleton_for()
    best = {side: float(np.min(np.linalg.norm(state.robot_points - sk.palm_position(
        endpoints, side), axis=1))) for side in ("right", "left")}
    return min(best, key=best.get)


# ---------------------------------------------------------------------- the search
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
        return min(self.candidates, key=lambda c: (_key(c.robustness), c.evaluation))

    def worst(self, n: int = N_WORST) -> list[Candidate]:
        """The ``n`` simulated candidates of lowest robustness."""
        simulated = [c for c in self.candidates if c.valid and c.result.get("status") == "ok"]
        return sorted(simulated, key=lambda c: (_key(c.robustness), c.evaluation))[:n]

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


def _key(value: float) -> float:
    return math.inf if value != value else value


def _vectors(optimizer: str, size: int, seed: int, popsize: int | None):
    """A generator protocol around the optimiser: ``ask()`` -> vectors, ``tell(X, f)``,
    ``stop()``, and a restart count."""
    if optimizer == "random":
        return _RandomSearch(size, seed, popsize)
    return _CMA(size, seed, popsize)


class _RandomSearch:
    def __init__(self, size: int, seed: int, popsize: int | None) -> None:
        self.rng = np.random.default_rng(seed)
        self.size = size
        self.popsize = popsize or 4 + int(3 * math.log(size))
        self.restarts = 0

    def ask(self) -> list[np.ndarray]:
        return list(self.rng.normal(0.0, SIGMA0, (self.popsize, self.size)))

    def tell(self, X: list[np.ndarray], f: list[float]) -> None:
        pass


class _CMA:
    def __init__(self, size: int, seed: int, popsize: int | None) -> None:
        self.size, self.seed, self.restarts = size, seed, 0
        self.popsize = popsize
        self._start()

    def _start(self) -> None:
        import cma

        options = {"seed": self.seed * 1009 + self.restarts + 1,  # cma: 0 means time-seeded
                   "verbose": -9, "verb_log": 0, "verb_disp": 0, "tolfun": 1e-6}
        if self.popsize:
            options["popsize"] = self.popsize * 2**self.restarts
        elif self.restarts:
            options["popsize"] = (4 + int(3 * math.log(self.size))) * 2**self.restarts
        self.es = cma.CMAEvolutionStrategy(np.zeros(self.size), SIGMA0, options)

    @property
    def population(self) -> int:
        return int(self.es.popsize)

    def ask(self) -> list[np.ndarray]:
        if self.es.stop():
            self.restarts += 1
            self._start()
        return [np.asarray(x, dtype=float) for x in self.es.ask()]

    def tell(self, X: list[np.ndarray], f: list[float]) -> None:
        if len(X) == self.es.popsize:
            self.es.tell(X, f)


def search(env_id: str, method: str, budget: int = DEFAULT_BUDGET, seed: int = 0,
           method_kwargs: dict[str, Any] | None = None, seconds: float = DEFAULT_SECONDS,
           optimizer: str = "cma", pool: EvaluationPool | None = None,
           popsize: int | None = None, arm: str | None = None,
           progress: Callable[[str], None] | None = None) -> SearchResult:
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
        arm: the perturbed arm (default: :func:`working_arm`).
        progress: called with a line after every generation.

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
    pool = pool or EvaluationPool(1)
    if own:
        pool.__enter__()
    start = time.perf_counter()
    vectors = _vectors(optimizer, space.size, seed, popsize)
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
                                            index=c.evaluation))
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
                        getattr(vectors, "restarts", 0))


# ---------------------------------------------------------------------- outputs
def motion_stem(result: SearchResult, rank: int) -> str:
    """File stem of the ``rank``-th worst motion (1 = worst) of a search."""
    return f"{result.env}__{result.method}__worst{rank}"


def save_worst(result: SearchResult, directory: Path, n: int = N_WORST,
               pool: EvaluationPool | None = None) -> list[dict[str, Any]]:
    """Write the ``n`` worst simulated motions of ``result`` as CSV motion files with a JSON
    sidecar each, replay every file once more (``pool``) and record whether it reproduced its
    robustness exactly; returns the sidecars' contents."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    factory = MotionFactory(result.space, result.seed)
    entries, tasks = [], []
    for rank, c in enumerate(result.worst(n), start=1):
        stem = motion_stem(result, rank)
        motion = factory.motion(c.x)
        path = factory.write(motion, directory / f"{stem}.csv")
        speed, acceleration = motion.hand_speeds(result.space.rate)
        p = motion.perturbation
        entries.append({
            "motion_file": path.name, "env": result.env_id, "method": result.method,
            "method_kwargs": result.method_kwargs, "seed": result.seed,
            "seconds": result.space.seconds, "rank": rank, "evaluation": c.evaluation,
            "robustness": c.robustness,
            "robot_caused_contacts": int(c.result.get("robot_caused_contacts", 0)),
            "iso_transient_exceeded": int(c.result.get("iso_transient_exceeded", 0)),
            "min_distance_m": c.result.get("min_distance_m"), "arm": result.arm,
            "peak_hand_speed_mps": speed, "peak_hand_acceleration_mps2": acceleration,
            "perturbation": {"knot_times_s": p.knot_times.tolist(),
                             "offsets_m": p.offsets.tolist(), "rates": p.rates.tolist()},
            "vector": [float(v) for v in c.x], "optimizer": result.optimizer,
            "replay": f"gym.make({result.env_id!r}, human='replay', motion_file=..., "
                      f"max_episode_seconds={result.space.seconds:g}), method "
                      f"{result.method} {result.method_kwargs or ''}, seed {result.seed}"})
        tasks.append(ReplayTask(result.env_id, result.method,
                                tuple(result.method_kwargs.items()), result.seed,
                                result.space.seconds, motion_file=str(path), index=rank))
    replays = (pool or EvaluationPool(1)).map(replay, tasks)
    for entry, again in zip(entries, replays, strict=True):
        entry["replayed_robustness"] = again["robustness"]
        entry["reproduced"] = bool(again["robustness"] == entry["robustness"])
        sidecar = directory / f"{Path(entry['motion_file']).stem}.json"
        sidecar.write_text(json.dumps(entry, indent=2, sort_keys=True) + "\n")
    return entries


def write_history(results: Sequence[SearchResult], path: Path) -> Path:
    """``history.csv``: one row per evaluation of every search (:data:`HISTORY_FIELDS`)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=HISTORY_FIELDS)
        writer.writeheader()
        for r in results:
            for c in r.candidates:
                writer.writerow({
                    "env": r.env, "method": r.method, "evaluation": c.evaluation,
                    "generation": c.generation, "robustness": repr(float(c.robustness)),
                    "valid": int(c.valid),
                    "robot_caused_contacts": c.result.get("robot_caused_contacts", ""),
                    "iso_transient_exceeded": c.result.get("iso_transient_exceeded", ""),
                    "min_distance_m": _fmt(c.result.get("min_distance_m")),
                    "approach_clearance_m": _fmt(c.result.get("approach_clearance_m")),
                    "violation": repr(float(c.violation))})
    return path


def _fmt(value: Any) -> str:
    return "" if value is None else repr(float(value))


def plot_convergence(results: Sequence[SearchResult], fig_dir: Path) -> list[Path]:
    """``convergence.png|svg``: the best robustness found against evaluations, one panel per
    env, one line per method (symlog axis: failures below 0)."""
    from matplotlib.figure import Figure

    from hri_safety_gym.evaluation.plots import _save, method_style, ordered_methods

    envs = list(dict.fromkeys(r.env for r in results))
    fig = Figure(figsize=(4.2 * len(envs), 3.4), layout="constrained")
    axes = fig.subplots(1, len(envs), squeeze=False)[0]
    for ax, env in zip(axes, envs, strict=True):
        mine = [r for r in results if r.env == env]
        methods = ordered_methods(r.method for r in mine)
        for rank, method in enumerate(methods):
            for r in (r for r in mine if r.method == method):
                best = r.best_so_far()
                best = np.where(np.isfinite(best), best, np.nan)
                label = method + (f" ({r.optimizer})" if r.optimizer != "cma" else "")
                ax.step(np.arange(1, len(best) + 1), best, where="post", label=label,
                        **method_style(method, rank, len(methods)))
        ax.axhline(0.0, color="k", lw=0.8)
        ax.axhline(-1.0, color="k", lw=0.6, ls=":")
        ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_title(env)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("best robustness (m; < 0: -energy ratio)")
        ax.legend(fontsize=7)
    return _save(fig, Path(fig_dir), "convergence")


REPORT_COLUMNS = ("env", "method", "optimizer", "budget", "simulated", "rejected (limits)",
                  "best robustness", "robot-caused contact found", "first at evaluation",
                  "ISO transient exceeded",
                  "worst motion", "replays exactly", "wall time (s)")
"""Columns of ``falsify.md``'s table."""


def summary_line(result: SearchResult, saved: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One line of the report's table (plain data)."""
    simulated = sum(c.valid for c in result.candidates)
    best = result.best
    return {"env": result.env, "method": result.method, "optimizer": result.optimizer,
            "method_kwargs": result.method_kwargs, "budget": result.budget,
            "simulated": simulated, "rejected": len(result.candidates) - simulated,
            "best_robustness": best.robustness if best.valid else math.nan,
            "best_evaluation": best.evaluation,
            "robot_caused_found": result.robot_caused_found,
            "first_failure": result.first_failure,
            "iso_exceeded_found": result.iso_exceeded_found,
            "worst_motion": saved[0]["motion_file"] if saved else "",
            "reproduced": all(s["reproduced"] for s in saved) if saved else None,
            "restarts": result.restarts, "wall_time_s": result.wall_time_s, "arm": result.arm}


def falsify_markdown(lines: Sequence[dict[str, Any]], settings: dict[str, Any],
                     figures: Sequence[str] = (), gif: str | None = None) -> str:
    """``falsify.md``'s text."""
    from hri_safety_gym.evaluation.report import markdown_table, report_header

    parts = [*report_header("hri-safety-gym falsification", settings),
             "Each search perturbs the env's own human motion within human limits (palm speed "
             "<= 2 m/s, ISO 13855; palm acceleration <= 16.4 m/s^2; no arm point faster than "
             "3 m/s; shoulder ranges; the arm above the table) and minimises the robustness: "
             "without a robot-caused contact, the smallest clearance (m) between the human and "
             "a robot point that the safe command moved toward it (>= 0); with one, minus the "
             "ISO/TS 15066 transient energy ratio at its worst onset (< 0: the method failed; "
             "< -1: the transient limit exceeded too). Contacts the human makes with a still or "
             "retreating robot are not failures. 'rejected' candidates broke a human limit and "
             "were not simulated; the budget counts them. Every saved motion was replayed from "
             "its file ('replays exactly': the same robustness, bit for bit).", ""]
    cells = []
    for line in lines:
        method = line["method"] + (" " + ",".join(f"{k}={v:g}" if isinstance(v, float)
                                                  else f"{k}={v}"
                                                  for k, v in line["method_kwargs"].items())
                                   if line["method_kwargs"] else "")
        best = line["best_robustness"]
        cells.append({"env": line["env"], "method": method, "optimizer": line["optimizer"],
                      "budget": line["budget"], "simulated": line["simulated"],
                      "rejected (limits)": line["rejected"],
                      "best robustness": "-" if best != best else f"{best:.4g}",
                      "robot-caused contact found": "yes" if line["robot_caused_found"]
                      else "no",
                      "first at evaluation": line["first_failure"] or "-",
                      "ISO transient exceeded": "yes" if line["iso_exceeded_found"] else "no",
                      "worst motion": f"motions/{line['worst_motion']}"
                      if line["worst_motion"] else "-",
                      "replays exactly": {None: "-", True: "yes", False: "NO"}[
                          line["reproduced"]],
                      "wall time (s)": f"{line['wall_time_s']:.0f}"})
    for method in dict.fromkeys(c["method"] for c in cells):
        parts += [f"## {method}", "",
                  markdown_table([c for c in cells if c["method"] == method], REPORT_COLUMNS), ""]
    if figures:
        parts += ["## Convergence", "", *[f"![convergence]({f})" for f in figures
                                          if f.endswith(".png")], ""]
    if gif:
        parts += ["## Worst case", "", f"![worst case]({gif})", ""]
    return "\n".join(parts)


def run_falsify(out_dir: Path, envs: Sequence[str], methods: Sequence[str],
                budget: int = DEFAULT_BUDGET, seed: int = 0,
                method_kwargs: dict[str, Any] | None = None, seconds: float = DEFAULT_SECONDS,
                optimizer: str = "cma", workers: int = 2, backend: str = "local",
                address: str | None = None, popsize: int | None = None, gif: bool = True,
                n_worst: int = N_WORST, progress: Callable[[str], None] | None = None
                ) -> tuple[list[dict[str, Any]], Path]:
    """One search per (env, method) into ``out_dir`` (see the module docstring); returns the
    report's table as data (:func:`summary_line`) and the report's path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    results, lines = [], []
    with EvaluationPool(workers, backend, address) as pool:
        for env_id in envs:
            for method in methods:
                result = search(env_id, method, budget, seed, method_kwargs, seconds,
                                optimizer, pool, popsize, progress=progress)
                saved = save_worst(result, out_dir / "motions", n_worst, pool)
                results.append(result)
                lines.append(summary_line(result, saved))
    write_history(results, out_dir / "history.csv")
    figures = [str(p.relative_to(out_dir)) for p in plot_convergence(results,
                                                                     out_dir / "figures")]
    gif_name = None
    if gif:
        gif_name = _record_worst(results, out_dir)
    settings = {"envs": ",".join(e.split("/")[-1] for e in envs), "methods": ",".join(methods),
                "method_kwargs": method_kwargs or "none", "budget": budget, "seed": seed,
                "episode": f"{seconds:g} s", "optimizer": optimizer, "workers": workers,
                "backend": backend}
    report = out_dir / "falsify.md"
    report.write_text(falsify_markdown(lines, settings, figures, gif_name))
    (out_dir / "summary.json").write_text(json.dumps(
        {"settings": {k: str(v) for k, v in settings.items()}, "searches": lines},
        indent=2, default=_json_default) + "\n")
    return lines, report


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, SearchSpace):
        return asdict(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _record_worst(results: Sequence[SearchResult], out_dir: Path) -> str | None:
    """``worst.gif``: the lowest-robustness motion over every search, as ``record`` films it."""
    from hri_safety_gym.evaluation.recording import record_episode
    from hri_safety_gym.methods import make_method

    ranked = [(r.worst(1)[0].robustness, i, r) for i, r in enumerate(results) if r.worst(1)]
    if not ranked:
        return None
    _, _, worst = min(ranked, key=lambda t: (_key(t[0]), t[1]))
    motion = out_dir / "motions" / f"{motion_stem(worst, 1)}.csv"
    env = make_method(worst.method, gym.make(
        worst.env_id, human="replay", motion_file=str(motion), render_mode="rgb_array",
        width=480, height=360, max_episode_seconds=worst.space.seconds), **worst.method_kwargs)
    record_episode(env, out_dir / "worst.gif", seed=worst.seed, fps=15.0)
    return "worst.gif"


# ---------------------------------------------------------------------- saved motions
def saved_motions(directory: str | Path) -> list[dict[str, Any]]:
    """The sidecars (with ``path``: the motion file's full path) of the motions saved in
    ``directory`` or its ``motions/`` folder, sorted by file name.

    Raises:
        ParameterError: no saved motion there.
    """
    directory = Path(directory)
    found = []
    for folder in (directory, directory / "motions"):
        for sidecar in sorted(folder.glob("*.json")):
            try:
                entry = json.loads(sidecar.read_text())
            except ValueError:
                continue
            if isinstance(entry, dict) and "motion_file" in entry and "env" in entry:
                entry["path"] = str(folder / entry["motion_file"])
                found.append(entry)
    if not found:
        raise ParameterError(f"{directory}: no saved motions (the .json sidecars of "
                             "'hri-safety-gym falsify')")
    return found


def motion_replay_tasks(entries: Iterable[dict[str, Any]], method: str | None = None,
                        controller: str | None = None,
                        allow_superhuman: bool = False) -> list[ReplayTask]:
    """A :class:`ReplayTask` per saved motion: its env, seed and episode length, behind
    ``method`` (None: the method and keywords it was found with); ``allow_superhuman``
    replays motions beyond the human limits (marked) instead of failing them."""
    return [ReplayTask(e["env"], method or e["method"],
                       () if method else tuple(e.get("method_kwargs", {}).items()),
                       int(e["seed"]), float(e["seconds"]), motion_file=e["path"], index=i,
                       controller=controller, allow_superhuman=allow_superhuman)
            for i, e in enumerate(entries)]
