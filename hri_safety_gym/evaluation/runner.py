"""The evaluation runner: every (env, method, episode) as one task, locally or on a Ray cluster.

Each task builds ``SafetyMonitor(make_method(method, gym.make(env, ...)))``, drives it with the
scripted :class:`~hri_safety_gym.baselines.TrajectoryPolicy` (or a saved policy) and returns one
row of metrics. Rows are appended to ``results.csv`` as tasks finish, so an interrupted run loses
nothing and ``resume`` skips what is done; ``settings.json`` beside it records every task's
settings, and a resumed run of other settings is refused (:mod:`~hri_safety_gym.evaluation.
resume`). A task that raises is recorded as failed with its error and the run goes on.

An episode stuck for good in a periodic loop (the robot blocked by the scripted human, which
repeats every 4 s) is ended early by
:class:`~hri_safety_gym.evaluation.fast_forward.LimitCycleDetector`; its metrics are those of the
loop repeated to the time limit and ``fast_forward_s`` says how much of it was repeated rather
than simulated.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from hri_safety_gym.envs.human.segments import SEGMENTS
from hri_safety_gym.errors import HRISafetyError, ParameterError, check_choice
from hri_safety_gym.evaluation.backends import BACKENDS, stream
from hri_safety_gym.evaluation.controllers import (
    as_controller,
    import_controller,
    load_saved_policy,
)
from hri_safety_gym.evaluation.fair import load_si_fit
from hri_safety_gym.evaluation.fast_forward import LimitCycleDetector
from hri_safety_gym.evaluation.resume import (
    SETTINGS_FILE,
    canonical,
    check_resume,
    read_settings,
    repair_tail,
    write_settings,
)
from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.evaluation.workers import single_threaded_torch
from hri_safety_gym.methods import make_method
from hri_safety_gym.safety import SafetyIndex
from hri_safety_gym.safety.perception import nearest_human_point
from hri_safety_gym.safety.safety_index import FIT_FILE
from hri_safety_gym.wrappers import GVM, STATS_KEY, SafetyMonitor, read_safety_state

ROW_FIELDS = ("env", "method", "episode", "seed", "human", "sensor", "irruption_rate",
              "superhuman_motion",
              "completion_time_s", "placements_done", "truncated", "contacts",
              "contacts_robot_caused", "contacts_human_caused", "contacts_robot_caused_closest",
              "actual_push_steps",
              "peak_contact_force_n", "contact_region", "peak_robot_caused_force_n",
              "iso_limit_exceeded", "iso_exceedance_steps", "iso_transient_exceedances",
              "iso_quasi_static_exceedances", "peak_relative_speed_mps", "max_energy_ratio",
              "max_quasi_static_ratio", "robot_speed_exceedances",
              "min_distance_m", "time_too_close_s", "time_close_s", "clearance_p1_m",
              "clearance_p5_m", "ssm_violation_time_s", "ssm_max_shortfall_m",
              "near_miss_count", "near_miss_max_energy_ratio", "mean_scale",
              "time_stopped_s", "wall_time_s", "fast_forward_s", "status", "error")
"""Columns of ``results.csv``: the task (``irruption_rate``: the stochastic human's irruptions
per minute when the task set it, else empty; ``superhuman_motion``: 1 when a replayed motion
breaks the human limits, allowed by ``allow_superhuman=True``, 0 for a replay within them, empty
without a replay), the episode metrics of
:func:`~hri_safety_gym.metrics.summarize` (contacts split into robot- and human-caused, forces
are MuJoCo's solver forces, the ISO/TS 15066 verdicts count robot-caused contacts only),
``fast_forward_s`` (simulated seconds not stepped but repeated from a periodic stall, see
:mod:`~hri_safety_gym.evaluation.fast_forward`; 0 when every step ran), then ``status``
("ok" | "failed") and the ``error`` of a failed episode."""

TRACE_FIELDS = ("time_s", "ee_speed_mps", "human_hand_speed_mps", "min_distance_m",
                "ee_clearance_m", "scale", "contact", "contact_force_n", "ee_x_m", "ee_y_m",
                "ee_z_m", "human_x_m", "human_y_m", "human_z_m", "phase")
"""Columns of the per-step traces ``steps/<env>__<method>__ep<episode>.csv`` (SI units);
``human_hand_speed_mps`` is the speed of the faster hand's centre (Fig. 4.12)."""

_HANDS = [SEGMENTS.index("RightHand"), SEGMENTS.index("LeftHand")]


@dataclass(frozen=True)
class EpisodeTask:
    """One episode to run.

    Attributes:
        env_id: ``HRISafety/*`` id.
        method: a method spec of :func:`~hri_safety_gym.methods.make_method` (a built-in or
            registered name, an entry point, ``package.module:attribute``), resolved where the
            episode runs.
        episode: episode index; the seed is ``seed``.
        human: the env's ``human=``.
        sensor: the env's ``sensor=``.
        trace_dir: where to write the per-step trace (None: no trace).
        policy: path of a saved policy (None: the scripted policy).
        controller: ``"package.module:attribute"`` of a controller (a callable
            ``obs -> action`` or an object with SB3's ``predict``), None: the policy or the
            scripted policy.
        si_params: path of fitted GVM-SI parameters (``calibrate-fair``), None for the defaults
            (the shipped fair fit, ``hri_safety_gym/data/si_params_fair.json``).
        apply: False to let the filter only compute (the robot follows the unfiltered command).
        fast_forward: end an episode whose loop has become periodic without task progress by
            repeating its last period to the time limit (False: step every step). Traced
            episodes always step every step.
        env_kwargs: further keyword arguments of the env (a ``variant`` joins the env's name in
            the results, e.g. ``TC5-v1-asymmetry``, and so does the stochastic human's
            ``irruption_rate``, e.g. ``Setup1-v1-irr30``, which also fills the
            ``irruption_rate`` column).
    """

    env_id: str
    method: str
    episode: int
    seed: int
    human: str = "scripted"
    sensor: str = "suit"
    trace_dir: str | None = None
    policy: str | None = None
    controller: str | None = None
    si_params: str | None = None
    apply: bool = True
    fast_forward: bool = True
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The env's name in the results: ``TC1-v1``, ``TC5-v1-asymmetry`` for a variant,
        ``Setup1-v1-irr30`` for a set irruption rate (per minute)."""
        variant = self.env_kwargs.get("variant")
        rate = self.env_kwargs.get("irruption_rate")
        return (short_name(self.env_id) + (f"-{variant}" if variant else "")
                + (f"-irr{float(rate):g}" if rate is not None else ""))

    @property
    def key(self) -> tuple[str, str, int, int]:
        """What identifies the task in ``results.csv`` (for resuming)."""
        return (self.name, self.method, self.episode, self.seed)


_KEY_FIELDS = ("env_id", "method", "episode", "seed")
_NAMED_KWARGS = ("variant", "irruption_rate")
"""Env keywords that the task's :attr:`~EpisodeTask.name` (and so its key) carries."""


def task_settings(task: EpisodeTask, digest: Callable[[str | Path], str] | None = None
                  ) -> dict[str, Any]:
    """Everything besides its key that changes a task's row: every field of the task but those
    of the key (``env_kwargs`` without those its name carries), ``traced`` for ``trace_dir`` (a
    traced episode is not fast-forwarded; where its trace goes does not count) and the SHA-256
    of each file it reads (``si_params``, the shipped fit when None; ``policy``; the env's
    ``motion_file``), as JSON gives them back.

    ``digest`` (path -> hex digest, default :func:`file_digest`) lets a caller read each file
    once for many tasks.
    """
    digest = digest or file_digest
    settings = {f.name: getattr(task, f.name) for f in fields(task)
                if f.name not in _KEY_FIELDS}
    settings["env_kwargs"] = {k: v for k, v in task.env_kwargs.items() if k not in _NAMED_KWARGS}
    settings["traced"] = settings.pop("trace_dir") is not None
    settings["si_params_sha256"] = digest(task.si_params or FIT_FILE)
    if task.policy is not None:
        settings["policy_sha256"] = digest(task.policy)
    motion = task.env_kwargs.get("motion_file")
    if motion is not None:
        settings["motion_file_sha256"] = digest(_motion_path(motion))
    return canonical(settings)


def file_digest(path: str | Path) -> str:
    """SHA-256 (hex) of the file's bytes; "no such file" when there is none."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except FileNotFoundError:
        return "no such file"


def _motion_path(name: str | Path) -> Path:
    """A motion file's path (a bare name of a shipped motion is found in ``MOTIONS_DIR``)."""
    from hri_safety_gym.envs.human.replay import MOTIONS_DIR  # loads the scenes: not at import

    path = Path(name)
    return path if path.exists() else MOTIONS_DIR / path


def short_name(env_id: str) -> str:
    """``HRISafety/TC1-v1`` -> ``TC1-v1``."""
    return env_id.split("/")[-1]


def _wrap(task: EpisodeTask, env):
    if task.si_params and task.method == "GVM-SI":
        params, threshold, geometry = load_si_fit(task.si_params)
        return GVM(env, SafetyIndex(params, geometry=geometry), threshold=threshold,
                   method="GVM-SI", apply=task.apply)
    return make_method(task.method, env, **({} if task.apply else {"apply": False}))


def load_controller(controller: str | None = None, policy: str | None = None) -> Any:
    """The controller of a task or command: the one ``controller`` names
    (``"package.module:attribute"``,
    :func:`~hri_safety_gym.evaluation.controllers.import_controller`), the saved SB3
    ``policy`` (``DIR/model.zip``, loaded by
    :func:`~hri_safety_gym.evaluation.controllers.load_saved_policy`: by default
    :func:`~hri_safety_gym.rl.load_policy`), or None (the scripted robot) without either.

    Raises:
        ParameterError: both given, or the one given cannot be loaded.
    """
    if controller is not None and policy is not None:
        raise ParameterError("give a controller or a policy, not both")
    if controller is not None:
        return import_controller(controller)
    return None if policy is None else load_saved_policy(policy)


def _controller(task: EpisodeTask, env, controller: Any = None):
    if controller is None:
        controller = load_controller(task.controller, task.policy)
    return as_controller(controller, env)


def superhuman_motion(env) -> int | str:
    """``results.csv``'s ``superhuman_motion`` of an env: 1 when it replays a motion beyond the
    human limits (:attr:`~hri_safety_gym.envs.human.replay.ReplayMotion.superhuman`), 0 for a
    replay within them, "" when its human is not a replay."""
    superhuman = getattr(env.unwrapped.motion, "superhuman", None)
    return "" if superhuman is None else int(superhuman)


def _trace_row(env, info: dict[str, Any]) -> tuple:
    state = read_safety_state(env)
    point = state.robot_point_names.index("r_ee")
    clearance, human = nearest_human_point(state, point)
    ee = state.robot_points[point]
    hri, filt = info["hri"], info.get("filter") or {}
    hands = env.unwrapped.motion.velocities(info["time"])[_HANDS].mean(axis=1)
    return (info["time"], hri["ee_speed"], float(np.linalg.norm(hands, axis=1).max()),
            hri["min_distance"], clearance,
            filt.get("scale", 1.0), int(hri["contact"]), hri["contact_force"], *ee, *human,
            filt.get("phase") or "")


def _torch_threads(task: EpisodeTask):
    """One torch thread while a saved policy runs (episodes run one per core), else nothing.
    Called after the policy is loaded: a loader that imported no torch runs it as it is."""
    if task.policy is None or "torch" not in sys.modules:
        return nullcontext()
    return single_threaded_torch()


def _play(task: EpisodeTask, env, controller) -> tuple[dict[str, Any], list[tuple]]:
    """Run the episode; its metrics (with ``fast_forward_s``) and its trace rows."""

    cycle = LimitCycleDetector(env, controller) \
        if task.fast_forward and task.trace_dir is None else None
    trace: list[tuple] = []
    for step in steps(env, controller, seed=task.seed):
        if task.trace_dir is not None:
            trace.append(_trace_row(env, step.info))
        if step.terminated or step.truncated:
            return {**step.info[STATS_KEY], "fast_forward_s": 0.0}, trace
        if cycle is not None and cycle.observe():
            return env.extend_periodic(cycle.steps), trace
    raise RuntimeError("the episode ended without a last step")   # steps() always ends one


def run_episode(task: EpisodeTask, controller: Any = None) -> dict[str, Any]:
    """Run one task; its metrics row (a failed episode gives ``status="failed"`` and the error).

    ``controller`` (in-process use only) overrides the task's policy: a callable ``obs -> action``
    or an object with SB3's ``predict``.
    """
    import gymnasium as gym


    row: dict[str, Any] = {k: "" for k in ROW_FIELDS}
    row.update(env=task.name, method=task.method, episode=task.episode,
               seed=task.seed, human=task.human, sensor=task.sensor,
               irruption_rate=task.env_kwargs.get("irruption_rate", ""))
    start = time.perf_counter()
    try:
        env = SafetyMonitor(_wrap(task, gym.make(task.env_id, human=task.human,
                                                 sensor=task.sensor, **task.env_kwargs)))
        row["superhuman_motion"] = superhuman_motion(env)
        controller = _controller(task, env, controller)
        with _torch_threads(task):
            episode, trace = _play(task, env, controller)
        env.close()
        row.update({k: episode[k] for k in ROW_FIELDS if k in episode})
        row["placements_done"] = "" if episode["placements_done"] is None \
            else episode["placements_done"]
        row["status"] = "ok"
        if task.trace_dir is not None:
            _write_trace(task, trace)
    except Exception as err:  # recorded, the run goes on
        row.update(status="failed", error=f"{type(err).__name__}: {err}")
        row["error"] += " | " + traceback.format_exc(limit=3).replace("\n", " ")[-400:]
    row["wall_time_s"] = time.perf_counter() - start
    return row


def _write_trace(task: EpisodeTask, rows: list[tuple]) -> None:
    path = Path(task.trace_dir) / f"{task.name}__{task.method}__ep{task.episode}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(TRACE_FIELDS)
        writer.writerows(rows)


REFERENCE_METHOD = "none"
"""The reference row: no method. In the setups it runs without the human (``human="none"``),
as the dissertation's "no method" was measured ("no safety method is applied and no human is
present, i.e., the robot moves freely", section 3.3.3)."""


def _human_of(env_id: str, method: str, human: str, reference_without_human: bool) -> str:
    if "/TC" in env_id:
        return "scripted"  # the test cases' motions are the cases
    if method == REFERENCE_METHOD and reference_without_human:
        return "none"
    return human


def plan(env_ids: Sequence[str], methods: Sequence[str], episodes: int, seed: int,
         human: str = "scripted", sensor: str = "suit", out_dir: Path | None = None,
         trace: Callable[[str], bool] = lambda env_id: "/TC" in env_id,
         reference_without_human: bool = True, **task_kwargs: Any) -> list[EpisodeTask]:
    """Every (env, method, episode) task; episode i of every env and method has seed ``seed + i``
    (the same human and target sequence for every method). Traces for the envs ``trace`` selects
    (the test cases by default) go to ``out_dir/steps``. The test cases' humans are scripted
    whatever ``human`` says (their motions are the cases). With ``reference_without_human``
    the reference method ("none") runs the setups with ``human="none"``, as the dissertation's
    reference; the ``human`` column of its rows says so."""
    steps = None if out_dir is None else str(Path(out_dir) / "steps")
    return [EpisodeTask(env_id, method, ep, seed + ep,
                        _human_of(env_id, method, human, reference_without_human),
                        sensor, steps if trace(env_id) else None, **task_kwargs)
            for env_id in env_ids for method in methods for ep in range(episodes)]


def gvm_si_experiments(methods: Sequence[str], seed: int, out_dir: Path | None = None,
                       **task_kwargs: Any) -> list[EpisodeTask]:
    """The GVM-SI experiments on TC-5's layout (the latest TC-5), traced: the fair comparison's
    approach (filters applied, Fig. 4.6), the asymmetry motion with the scalers computed but not
    applied (Fig. 4.8) and TC-5's computed-not-applied case (Fig. 4.13), for the methods among
    M-4 and GVM-SI."""
    from hri_safety_gym.envs import TEST_CASE_IDS

    steps = None if out_dir is None else str(Path(out_dir) / "steps")
    chosen = [m for m in methods if m in ("M-4", "GVM-SI")]
    return [EpisodeTask(TEST_CASE_IDS[4], method, 0, seed, trace_dir=steps,
                        apply=variant == "approach", env_kwargs={"variant": variant},
                        **task_kwargs)
            for variant in ("approach", "asymmetry", "computed") for method in chosen]


def _check_columns(results_csv: Path) -> None:
    """Refuse to append to a ``results.csv`` whose columns are not :data:`ROW_FIELDS`."""

    with results_csv.open(newline="") as fh:
        header = tuple(next(csv.reader(fh), ()))
    if header != ROW_FIELDS:
        missing = sorted(set(ROW_FIELDS) - set(header))
        raise HRISafetyError(f"cannot resume {results_csv}: its columns differ from this "
                             f"version's (missing {missing or 'none'}, {len(header)} columns); "
                             "evaluate into a new --out")


def finished_keys(results_csv: Path) -> set[tuple[str, str, int, int]]:
    """Keys of the tasks already done (status ok) in an existing ``results.csv``."""
    if not results_csv.exists():
        return set()
    with results_csv.open(newline="") as fh:
        return {(r["env"], r["method"], int(r["episode"]), int(r["seed"]))
                for r in csv.DictReader(fh) if r.get("status") == "ok"}


def run(tasks: Sequence[EpisodeTask], results_csv: Path, workers: int = 1,
        backend: str = "local", address: str | None = None, resume: bool = False,
        progress: bool = True) -> list[dict[str, Any]]:
    """Run the tasks and append their rows to ``results_csv`` as they finish.

    Args:
        tasks: from :func:`plan`.
        results_csv: the results file (created with its header when new or not resuming).
        workers: processes of the local backend.
        backend: "local" (a process pool) or "ray" (``ray.init(address)``, local if None).
        resume: keep an existing file and skip the tasks it already has as "ok" (a cut last
            row is dropped first); refused when its rows were run with other settings than
            the tasks' (``settings.json`` beside it, :mod:`~hri_safety_gym.evaluation.resume`).
        progress: show a progress bar with an ETA.

    Returns:
        The rows of this run (not those skipped).

    Raises:
        ParameterError: a task's ``si_params`` file is not a GVM-SI parameter file (before any
            episode runs).
        HRISafetyError: ``resume`` into results of other columns or other settings (naming the
            setting that differs).
    """
    from tqdm.auto import tqdm


    check_choice("backend", backend, BACKENDS)
    for path in dict.fromkeys(t.si_params for t in tasks if t.si_params):
        load_si_fit(path)   # a bad file fails here, not in every GVM-SI episode
    results_csv.parent.mkdir(parents=True, exist_ok=True)
    digest = functools.cache(file_digest)
    planned = {t.key: task_settings(t, digest) for t in tasks}
    settings_json = results_csv.with_name(SETTINGS_FILE)
    resuming = resume and results_csv.exists()
    if resuming:
        repair_tail(results_csv)
        resuming = results_csv.stat().st_size > 0    # a cut header leaves nothing to resume
    recorded = {}
    if resuming:
        _check_columns(results_csv)
        recorded = read_settings(settings_json)
        check_resume(results_csv, recorded, planned)
    write_settings(settings_json, {**recorded, **planned})
    done = finished_keys(results_csv) if resuming else set()
    todo = [t for t in tasks if t.key not in done]
    if not resuming:
        with results_csv.open("w", newline="") as fh:
            csv.DictWriter(fh, fieldnames=ROW_FIELDS).writeheader()
    source = stream(run_episode, todo, workers, backend, address)
    rows = []
    with results_csv.open("a", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=ROW_FIELDS)
        for row in tqdm(source, total=len(todo), desc="episodes", unit="ep",
                        disable=not progress):
            writer.writerow(row)
            fh.flush()
            rows.append(row)
    return rows


def read_results(results_csv: Path) -> list[dict[str, str]]:
    """The rows of a ``results.csv``."""
    with Path(results_csv).open(newline="") as fh:
        return list(csv.DictReader(fh))

