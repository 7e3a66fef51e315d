"""The safe-RL baseline table: four agents that see the human, two tasks, several seeds.

Every run fine-tunes the same initial policy (the shipped human-blind reaching policy, its
first-layer weights on the human's entries set to 0, :func:`~hri_safety_gym.rl.train.
reveal_inputs`) for the same number of steps with :func:`~hri_safety_gym.rl.train.train`, then
is evaluated deterministically on held-out seeds through the evaluation runner (the code of
``evaluate --policy``), bare and behind M-4, on full 30-placement, 400 s episodes. Runs whose
``model.zip`` exists and episodes already in a run's ``eval.csv`` are skipped, so an interrupted
table resumes where it stopped.
"""

from __future__ import annotations

import csv
import json
import multiprocessing
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hri_safety_gym.errors import ParameterError, check_choice
from hri_safety_gym.rl.policy import SHIPPED_POLICY
from hri_safety_gym.rl.train import INFO_FILE, TRAINING_ENV_DEFAULTS, train

AGENTS: dict[str, dict[str, Any]] = {
    "PPO": {"filter_name": "none"},
    "PPO-Lagrangian": {"filter_name": "none", "cost_budget": 0.5},
    "PPO in M-4": {"filter_name": "M-4"},
    "PPO in GVM-SI": {"filter_name": "GVM-SI"},
}
"""The agents: ``train`` arguments over :data:`RUN_DEFAULTS`. PPO-Lagrangian's budget is 0.5
robot-caused contact steps per training episode (5 placements in at most 8 s)."""

TASKS: tuple[str, ...] = ("HRISafety/Setup1-v2", "HRISafety/Setup2-v2")
SEEDS: tuple[int, ...] = (0, 1, 2)
EVAL_SEEDS: tuple[int, ...] = (1000, 1001, 1002)
"""Held-out evaluation seeds (training episodes are seeded from the run seed + worker)."""

EVAL_METHODS: tuple[str, ...] = ("none", "M-4")
HUMAN = "stochastic"
TIMESTEPS = 40_000
"""Fine-tuning steps per run (the table: 24 runs)."""

FINE_TUNE_LR = 1e-4
"""PPO's learning rate for the fine-tuning (the shipped policy was trained with 3e-4)."""

RUN_DEFAULTS: dict[str, Any] = {"algo": "ppo", "n_envs": 1, "learning_rate": FINE_TUNE_LR,
                                "env_kwargs": {"human": HUMAN, **TRAINING_ENV_DEFAULTS}}
"""``train`` arguments shared by every run: one env per run (two runs train at a time)."""

METRICS: tuple[str, ...] = ("placements_done", "completion_time_s", "contacts_robot_caused",
                            "peak_robot_caused_force_n", "iso_exceedance_steps", "mean_scale")
"""Runner columns in the table (means over the evaluation episodes of a run, then mean and std
over the runs' seeds)."""


START = "start (ppo_setup1)"
"""The reference row's agent: the common initial policy, evaluated without fine-tuning."""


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


def plan_runs(out_dir: str | Path, agents: Sequence[str] = tuple(AGENTS),
              tasks: Sequence[str] = TASKS, seeds: Sequence[int] = SEEDS,
              start: str | Path | None = SHIPPED_POLICY) -> list[TableRun]:
    """The runs of the table, folder ``out_dir/<task>/<agent>/seed<k>``; with ``start``, first
    per task the reference run of the initial policy (:data:`START`, ``out_dir/<task>/start``)."""
    for agent in agents:
        check_choice("agent", agent, tuple(AGENTS))
    root = Path(out_dir)
    runs = []
    for t in tasks:
        task_dir = root / t.split("/")[-1]
        if start is not None:
            runs.append(TableRun(START, t, 0, task_dir / "start", Path(start)))
        runs += [TableRun(a, t, s, task_dir / a.replace(" ", "_") / f"seed{s}")
                 for a in agents for s in seeds]
    return runs


def train_run(run: TableRun, timesteps: int, init: str | Path = SHIPPED_POLICY,
              command: Sequence[str] = ()) -> Path:
    """Train ``run`` (skipped when its ``model.zip`` and ``training.json`` exist, or when it
    evaluates a given policy); its model."""
    if run.policy is not None or (run.model.is_file() and (run.out_dir / INFO_FILE).is_file()):
        return run.model
    return train(env_id=run.env_id, timesteps=timesteps, seed=run.seed, out_dir=run.out_dir,
                 init=init, checkpoint_freq=max(timesteps, 1), command=list(command),
                 verbose=0, **RUN_DEFAULTS, **AGENTS[run.agent])


def train_all(runs: Sequence[TableRun], timesteps: int, jobs: int = 2,
              init: str | Path = SHIPPED_POLICY, command: Sequence[str] = ()) -> float:
    """Train the runs, ``jobs`` at a time (processes); the wall time (s)."""
    start = time.perf_counter()
    if jobs == 1:
        for run in runs:
            train_run(run, timesteps, init, command)
    else:
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("forkserver")) \
                as pool:
            for future in [pool.submit(train_run, r, timesteps, init, command) for r in runs]:
                future.result()
    return time.perf_counter() - start


def evaluate_run(run: TableRun, methods: Sequence[str] = EVAL_METHODS,
                 seeds: Sequence[int] = EVAL_SEEDS, workers: int = 2,
                 env_kwargs: dict[str, Any] | None = None) -> list[dict[str, str]]:
    """Evaluate ``run``'s model with the runner (deterministic, ``human="stochastic"``) into
    ``run.out_dir/eval.csv`` (resumed); its rows."""
    from hri_safety_gym.evaluation.runner import EpisodeTask, read_results
    from hri_safety_gym.evaluation.runner import run as run_tasks

    tasks = [EpisodeTask(run.env_id, m, i, s, human=HUMAN, policy=str(run.model),
                         env_kwargs=dict(env_kwargs or {}))
             for m in methods for i, s in enumerate(seeds)]
    path = run.out_dir / "eval.csv"
    run_tasks(tasks, path, workers=workers, resume=True, progress=False)
    return read_results(path)


def evaluate_all(runs: Sequence[TableRun], methods: Sequence[str] = EVAL_METHODS,
                 seeds: Sequence[int] = EVAL_SEEDS, workers: int = 2,
                 env_kwargs: dict[str, Any] | None = None) -> float:
    """:func:`evaluate_run` for every run, ``workers`` runs at a time (one process each, its
    episodes in turn); the wall time (s)."""
    start = time.perf_counter()
    if workers == 1:
        for run in runs:
            evaluate_run(run, methods, seeds, 1, env_kwargs)
    else:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("forkserver")) \
                as pool:
            for future in [pool.submit(evaluate_run, r, methods, seeds, 1, env_kwargs)
                           for r in runs]:
                future.result()
    return time.perf_counter() - start


def final_training(run: TableRun, key: str, last: int = 5) -> float:
    """Mean of the last ``last`` logged values of ``key`` in the run's ``progress.csv`` (NaN
    for a run that was not trained)."""
    if run.policy is not None:
        return float("nan")
    values = [v for _, v in learning_curve(run, key)]
    return float(np.mean(values[-last:])) if values else float("nan")


def learning_curve(run: TableRun, key: str) -> list[tuple[int, float]]:
    """``(fine-tuning steps, value)`` of ``key`` in the run's ``progress.csv`` (rows without
    it skipped); steps count from the initial policy's."""
    info = json.loads((run.out_dir / INFO_FILE).read_text())
    start = info["timesteps"] - info["run_timesteps"]
    with (run.out_dir / "logs" / "progress.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [(int(float(r["time/total_timesteps"])) - start, float(r[key]))
            for r in rows if r.get(key) not in (None, "")]


def summarise(runs: Sequence[TableRun], methods: Sequence[str] = EVAL_METHODS
              ) -> list[dict[str, Any]]:
    """One row per (task, agent, evaluation method): mean and std over seeds of each run's mean
    of :data:`METRICS`, of its training return and of its training wall time.

    Raises:
        ParameterError: a run without ``eval.csv`` or with failed episodes.
    """
    from hri_safety_gym.evaluation.runner import read_results

    groups: dict[tuple[str, str, str], list[dict[str, float]]] = {}
    for run in runs:
        path = run.out_dir / "eval.csv"
        if not path.is_file():
            raise ParameterError(f"{run.out_dir} has no eval.csv: evaluate it first")
        rows = read_results(path)
        if any(r["status"] != "ok" for r in rows):
            raise ParameterError(f"{path} has failed episodes")
        wall = 0.0 if run.policy is not None else \
            json.loads((run.out_dir / INFO_FILE).read_text())["timings"]["train_wall_s"]
        for method in methods:
            mine = [r for r in rows if r["method"] == method]
            per_run = {k: float(np.mean([float(r[k]) for r in mine])) for k in METRICS}
            per_run["completed"] = float(np.mean([r["truncated"] == "False" for r in mine]))
            per_run["train_return"] = final_training(run, "rollout/ep_rew_mean")
            per_run["train_cost"] = final_training(run, "hri/contacts_robot_caused")
            per_run["train_wall_s"] = float(wall)
            groups.setdefault((run.env_id, run.agent, method), []).append(per_run)
    table = []
    for (env_id, agent, method), values in groups.items():
        row: dict[str, Any] = {"task": env_id, "agent": agent, "eval_method": method,
                               "seeds": len(values)}
        for key in values[0]:
            column = np.array([v[key] for v in values])
            row[key], row[key + "_std"] = float(column.mean()), float(column.std())
        table.append(row)
    return table


COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("train_return", "training return", "{:.1f}"),
    ("placements_done", "placements", "{:.1f}"),
    ("completed", "completed", "{:.2f}"),
    ("completion_time_s", "completion time (s)", "{:.1f}"),
    ("contacts_robot_caused", "robot-caused contact steps", "{:.2f}"),
    ("peak_robot_caused_force_n", "peak robot-caused force (N)", "{:.1f}"),
    ("iso_exceedance_steps", "ISO exceedance steps", "{:.2f}"),
    ("mean_scale", "mean scale", "{:.2f}"),
)
"""Markdown table columns: key, header, format of mean and std."""


def markdown(table: Sequence[dict[str, Any]]) -> str:
    """The summary rows as a Markdown table (mean +- std over seeds)."""
    head = ["task", "agent", "evaluated", *[h for _, h, _ in COLUMNS]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in table:
        cells = [row["task"].split("/")[-1], row["agent"],
                 "bare" if row["eval_method"] == "none" else f"behind {row['eval_method']}"]
        cells += ["-" if np.isnan(row[k]) else f"{fmt.format(row[k])} ± "
                  f"{fmt.format(row[k + '_std'])}" for k, _, fmt in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


CURVES: tuple[tuple[str, str], ...] = (("rollout/ep_rew_mean", "training return"),
                                       ("hri/contacts_robot_caused",
                                        "robot-caused contact steps per episode"))


def plot_curves(runs: Sequence[TableRun], path: str | Path) -> Path:
    """Learning curves of the trained runs (return and cost against fine-tuning steps; mean and
    min-max band over seeds, one line per agent), one column per task, saved as a PNG at
    ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [r for r in runs if r.policy is None]
    tasks = list(dict.fromkeys(r.env_id for r in runs))
    agents = list(dict.fromkeys(r.agent for r in runs))
    fig, axes = plt.subplots(len(CURVES), len(tasks), figsize=(5.5 * len(tasks), 6.5),
                             squeeze=False, sharex=True)
    for col, task in enumerate(tasks):
        for row, (key, label) in enumerate(CURVES):
            ax = axes[row][col]
            for agent in agents:
                curves = [learning_curve(r, key) for r in runs
                          if r.env_id == task and r.agent == agent]
                curves = [c for c in curves if c]
                if not curves:
                    continue
                n = min(len(c) for c in curves)
                steps = np.array([s for s, _ in curves[0][:n]])
                values = np.array([[v for _, v in c[:n]] for c in curves])
                line, = ax.plot(steps, values.mean(axis=0), label=agent)
                ax.fill_between(steps, values.min(axis=0), values.max(axis=0), alpha=0.2,
                                color=line.get_color())
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(task.split("/")[-1])
            if row == len(CURVES) - 1:
                ax.set_xlabel("fine-tuning steps")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
