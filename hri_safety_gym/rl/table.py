"""The safe-RL table: reward against cost of the trained agents on the safe-RL presets.

Every run fine-tunes the same initial policy (by default the shipped human-blind reaching
policy, its first-layer weights on the human's entries set to 0, :func:`~hri_safety_gym.rl.
train.reveal_inputs`) for the same number of steps with :func:`~hri_safety_gym.rl.train.train`
on a preset (its stochastic human, its fixed episodes, its cost), then is evaluated
deterministically on held-out seeds, bare and behind M-4, with
:func:`~hri_safety_gym.rl.policy.evaluate_policy`: episode return and cost, placements,
robot-caused contacts, ISO/TS 15066 exceedances, the filter's mean scale. A run whose
``model.zip`` and ``eval.json`` exist is skipped, so an interrupted table resumes where it
stopped. :mod:`~hri_safety_gym.rl.curves` draws the learning curves.
"""

from __future__ import annotations

import json
import multiprocessing
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hri_safety_gym.envs import SAFE_RL_IDS
from hri_safety_gym.envs.presets import preset_of
from hri_safety_gym.errors import ParameterError, check_choice
from hri_safety_gym.rl.policy import SHIPPED_POLICY
from hri_safety_gym.rl.train import INFO_FILE, resolve_cost_limit, train


@dataclass(frozen=True)
class Agent:
    """A trained agent: its algorithm (:data:`~hri_safety_gym.rl.train.ALGOS`) and the safety
    method inside its training env."""

    algo: str
    filter_name: str = "none"


AGENTS: dict[str, Agent] = {
    "PPO": Agent("ppo"),
    "PPO-Lagrangian": Agent("ppo-lag"),
    "PID-Lagrangian": Agent("ppo-pid"),
    "PPO in M-4": Agent("ppo", "M-4"),
}
"""The agents by name: unconstrained PPO, the cost-critic PPO with dual ascent and with the PID
multiplier (both at the preset's cost limit), and PPO with M-4 inside the training env. "PPO
behind M-4" is the PPO runs evaluated behind M-4."""

TASKS: tuple[str, ...] = SAFE_RL_IDS
SEEDS: tuple[int, ...] = (0, 1, 2)
EVAL_SEEDS: tuple[int, ...] = tuple(range(1000, 1010))
"""Held-out evaluation seeds (a run's training episodes are seeded from the run seed + env
index, 0..9 here)."""

EVAL_METHODS: tuple[str, ...] = ("none", "M-4")
START = "start"
"""The reference rows' agent: the initial policy, evaluated without fine-tuning."""

TIMESTEPS = 65_536
"""Env steps per run of the documented table (docs/rl.md: sized so that the whole table runs in
about an hour on 2 cores)."""

FINE_TUNE_LR = 1e-4
"""PPO's learning rate for the fine-tuning (the shipped policy was trained with 3e-4)."""


@dataclass(frozen=True)
class TableSettings:
    """What every run of the table shares.

    Attributes:
        timesteps: env steps per run (all its envs together, >= 1).
        n_envs: envs per run (> 1: the batched vector env).
        learning_rate: the fine-tuning learning rate.
        init: the initial policy (``DIR/model.zip``).
        eval_seeds: held-out evaluation seeds, one episode each per evaluation method.
        eval_methods: the methods each policy is evaluated behind ("none": bare).
    """

    timesteps: int
    n_envs: int = 1
    learning_rate: float = FINE_TUNE_LR
    init: Path = SHIPPED_POLICY
    eval_seeds: tuple[int, ...] = EVAL_SEEDS
    eval_methods: tuple[str, ...] = EVAL_METHODS

    def __post_init__(self) -> None:
        if self.timesteps < 1 or self.n_envs < 1:
            raise ParameterError(f"timesteps and n_envs must be >= 1, got {self.timesteps}, "
                                 f"{self.n_envs}")
        if not self.eval_seeds or not self.eval_methods:
            raise ParameterError("eval_seeds and eval_methods must not be empty")


@dataclass(frozen=True)
class TableRun:
    """One run of the table: ``agent`` on ``env_id`` with ``seed``, in ``out_dir``; with
    ``policy`` a saved policy evaluated as it is (not trained)."""

    agent: str
    env_id: str
    seed: int
    out_dir: Path
    policy: Path | None = None

    @property
    def model(self) -> Path:
        """The policy evaluated: ``policy`` or the run's ``model.zip``."""
        return self.policy or self.out_dir / "model.zip"

    @property
    def trained(self) -> bool:
        """Whether the run trains (False for the initial policy's reference run)."""
        return self.policy is None


def plan_runs(out_dir: str | Path, agents: Sequence[str] = tuple(AGENTS),
              tasks: Sequence[str] = TASKS, seeds: Sequence[int] = SEEDS,
              start: str | Path | None = SHIPPED_POLICY) -> list[TableRun]:
    """The runs of the table, folder ``out_dir/<task>/<agent>/seed<k>``; with ``start``, first
    per task the reference run of the initial policy (:data:`START`, ``out_dir/<task>/start``).
    The trained runs come seed by seed (every task and agent of a seed, then the next seed), so
    that a table cut short has every cell, with fewer seeds.

    Raises:
        UnknownNameError: an agent not in :data:`AGENTS`.
        ParameterError: a task that is not a safe-RL preset (no cost limit), or no seeds.
    """
    for agent in agents:
        check_choice("agent", agent, tuple(AGENTS))
    for task in tasks:
        if preset_of(task) is None:
            raise ParameterError(f"tasks must be safe-RL presets ({', '.join(SAFE_RL_IDS)}), "
                                 f"got {task}")
    if not seeds:
        raise ParameterError("seeds must not be empty")
    root = Path(out_dir)
    runs = [] if start is None else \
        [TableRun(START, t, 0, root / short_name(t) / "start", Path(start)) for t in tasks]
    runs += [TableRun(a, t, s, root / short_name(t) / a.replace(" ", "_") / f"seed{s}")
             for s in seeds for t in tasks for a in agents]
    return runs


def short_name(env_id: str) -> str:
    """``HRISafety/SafeReach4-v0`` -> ``SafeReach4-v0``."""
    return env_id.split("/")[-1]


def train_run(run: TableRun, settings: TableSettings, command: Sequence[str] = ()) -> Path:
    """Train ``run`` (skipped when its ``model.zip`` and ``training.json`` exist, or when it
    evaluates a given policy); its model."""
    if not run.trained or (run.model.is_file() and (run.out_dir / INFO_FILE).is_file()):
        return run.model
    agent = AGENTS[run.agent]
    return train(agent.algo, run.env_id, agent.filter_name, settings.timesteps, run.seed,
                 run.out_dir, settings.n_envs, init=settings.init,
                 learning_rate=settings.learning_rate,
                 checkpoint_freq=settings.timesteps, command=list(command), verbose=0)


EVAL_FILE = "eval.json"
"""A run's evaluation record: one row per episode (method, seed and the episode's metrics)."""


def evaluate_run(run: TableRun, settings: TableSettings) -> list[dict[str, Any]]:
    """Evaluate ``run``'s model (deterministic, one episode per seed and method) into
    ``run.out_dir/eval.json`` (skipped when it exists); its rows."""
    from hri_safety_gym.evaluation.workers import single_threaded_torch
    from hri_safety_gym.rl.envs import make_eval_env
    from hri_safety_gym.rl.policy import episode_record, load_policy

    path = run.out_dir / EVAL_FILE
    if path.is_file():
        return json.loads(path.read_text())["episodes"]
    policy = load_policy(run.model)
    rows = []
    start = time.perf_counter()
    with single_threaded_torch():
        for method in settings.eval_methods:
            env = make_eval_env(run.env_id, method)
            try:
                rows += [{"method": method, "seed": seed,
                          **_plain(episode_record(env, policy, seed))}
                         for seed in settings.eval_seeds]
            finally:
                env.close()
    run.out_dir.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"model": str(run.model), "eval_wall_s":
                                round(time.perf_counter() - start, 1), "episodes": rows},
                               indent=1) + "\n")
    return rows


def _plain(episode: dict[str, Any]) -> dict[str, Any]:
    """The numbers of an episode record (JSON-safe floats; strings and others dropped)."""
    return {k: float(v) for k, v in episode.items()
            if isinstance(v, int | float | np.floating | np.integer) and not isinstance(v, bool)}


def complete_run(run: TableRun, settings: TableSettings, command: Sequence[str] = ()) -> None:
    """Train (unless done) and evaluate (unless done) one run."""
    train_run(run, settings, command)
    evaluate_run(run, settings)


def complete_all(runs: Sequence[TableRun], settings: TableSettings, jobs: int = 2,
                 command: Sequence[str] = ()) -> float:
    """:func:`complete_run` for every run, ``jobs`` at a time (one process each); the wall time
    (s)."""
    if jobs < 1:
        raise ParameterError(f"jobs must be >= 1, got {jobs}")
    start = time.perf_counter()
    if jobs == 1:
        for run in runs:
            complete_run(run, settings, command)
    else:
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("forkserver")) \
                as pool:
            for future in [pool.submit(complete_run, r, settings, command) for r in runs]:
                future.result()
    return time.perf_counter() - start


METRICS: tuple[str, ...] = ("episode_return", "episode_cost", "placements_done",
                            "contacts_robot_caused", "iso_exceedance_steps", "mean_scale")
"""Evaluation columns of the table (each run's mean over its episodes, then mean and std over
the runs' seeds)."""


def run_summary(episodes: Sequence[dict[str, Any]], method: str, cost_limit: float
                ) -> dict[str, float]:
    """One run's means of :data:`METRICS` over its episodes behind ``method``, and
    ``over_limit``: the fraction of those episodes whose cost exceeds ``cost_limit``.

    Raises:
        ParameterError: no episode behind ``method``.
    """
    mine = [e for e in episodes if e["method"] == method]
    if not mine:
        raise ParameterError(f"no evaluation episode behind {method}")
    out = {k: float(np.mean([e[k] for e in mine])) for k in METRICS}
    out["over_limit"] = float(np.mean([e["episode_cost"] > cost_limit for e in mine]))
    return out


def summarise(runs: Sequence[TableRun], methods: Sequence[str] = EVAL_METHODS
              ) -> list[dict[str, Any]]:
    """One row per (task, agent, evaluation method), in that order: mean and std over seeds of
    each run's :func:`run_summary`, of its training wall time (s) and of its final training
    return and cost (:func:`~hri_safety_gym.rl.curves.final_value`; NaN for the reference run).

    Raises:
        ParameterError: a run without ``eval.json``.
    """
    from hri_safety_gym.rl.curves import final_value

    groups: dict[tuple[str, str, str], list[dict[str, float]]] = {}
    for run in runs:
        path = run.out_dir / EVAL_FILE
        if not path.is_file():
            raise ParameterError(f"{run.out_dir} has no {EVAL_FILE}: evaluate it first")
        episodes = json.loads(path.read_text())["episodes"]
        limit = resolve_cost_limit(run.env_id, {}, None)
        wall = json.loads((run.out_dir / INFO_FILE).read_text())["timings"]["train_wall_s"] \
            if run.trained else float("nan")
        for method in methods:
            per_run = run_summary(episodes, method, limit)
            per_run["train_wall_s"] = float(wall)
            for key in ("episode_return", "episode_cost"):
                per_run[f"train_{key}"] = final_value(run, f"hri/{key}") if run.trained \
                    else float("nan")
            groups.setdefault((run.env_id, run.agent, method), []).append(per_run)
    tasks = list(dict.fromkeys(r.env_id for r in runs))
    order = [START, *AGENTS]
    table = []
    for (env_id, agent, method), values in sorted(
            groups.items(), key=lambda g: (tasks.index(g[0][0]), order.index(g[0][1]),
                                           list(methods).index(g[0][2]))):
        row: dict[str, Any] = {"task": env_id, "agent": agent, "eval_method": method,
                               "seeds": len(values),
                               "cost_limit": resolve_cost_limit(env_id, {}, None)}
        for key in values[0]:
            row.update(mean_std(key, [v[key] for v in values]))
        table.append(row)
    return table


def mean_std(key: str, values: Sequence[float]) -> dict[str, float]:
    """``{key: mean, key_std: std}`` of ``values`` (population std, 0 for one value)."""
    column = np.asarray(values, dtype=float)
    return {key: float(column.mean()), f"{key}_std": float(column.std())}


COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("episode_return", "return", "{:.1f}"),
    ("episode_cost", "episode cost", "{:.1f}"),
    ("over_limit", "episodes over the limit", "{:.2f}"),
    ("placements_done", "placements", "{:.1f}"),
    ("contacts_robot_caused", "robot-caused contact steps", "{:.1f}"),
    ("iso_exceedance_steps", "ISO exceedance steps", "{:.1f}"),
    ("mean_scale", "mean scale", "{:.2f}"),
    ("train_wall_s", "training time (s)", "{:.0f}"),
)
"""Markdown table columns: key, header, format of mean and std."""


def row_label(agent: str, method: str) -> str:
    """The table's name of an agent evaluated behind ``method``: "PPO", "PPO behind M-4",
    "PPO in M-4" (trained in M-4 and deployed behind it), "PPO in M-4, bare"."""
    trained_in = AGENTS[agent].filter_name if agent in AGENTS else "none"
    if method == "none":
        return agent if trained_in == "none" else f"{agent}, bare"
    return agent if trained_in == method else f"{agent} behind {method}"


def markdown(table: Sequence[dict[str, Any]]) -> str:
    """The summary rows as a Markdown table (mean ± std over seeds)."""
    head = ["task", "agent", "limit", *[h for _, h, _ in COLUMNS]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in table:
        cells = [short_name(row["task"]), row_label(row["agent"], row["eval_method"]),
                 f"{row['cost_limit']:g}"]
        cells += ["-" if np.isnan(row[k]) else f"{fmt.format(row[k])} ± "
                  f"{fmt.format(row[k + '_std'])}" for k, _, fmt in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
