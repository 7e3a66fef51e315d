"""Learning curves of training runs: read from a run's ``logs/progress.csv``, drawn per task.

The keys are those :func:`~hri_safety_gym.rl.train.train` logs, e.g. ``hri/episode_return``
(the mean return of the episodes finished in a rollout) and ``hri/episode_cost`` (their mean
cost). Anything with an ``out_dir`` (a :class:`~hri_safety_gym.rl.table.TableRun`) is a run.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.rl.train import INFO_FILE

CURVES: tuple[tuple[str, str], ...] = (("hri/episode_return", "training episode return"),
                                       ("hri/episode_cost", "training episode cost"))
"""The curves drawn by :func:`plot_curves`: log key and axis label."""


def learning_curve(run: Any, key: str) -> list[tuple[int, float]]:
    """``(steps of this run, value)`` of ``key`` in the run's ``progress.csv`` (rows without it
    skipped); the steps count from the initial policy's."""
    info = json.loads((Path(run.out_dir) / INFO_FILE).read_text())
    start = info["timesteps"] - info["run_timesteps"]
    with (Path(run.out_dir) / "logs" / "progress.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [(int(float(r["time/total_timesteps"])) - start, float(r[key]))
            for r in rows if r.get(key) not in (None, "")]


def final_value(run: Any, key: str, last: int = 5) -> float:
    """Mean of the last ``last`` logged values of ``key`` (NaN when none was logged)."""
    values = [v for _, v in learning_curve(run, key)]
    return float(np.mean(values[-last:])) if values else float("nan")


def moving_average(values: Sequence[float], window: int) -> np.ndarray:
    """The trailing mean of the last ``window`` values at each point (fewer at the start)."""
    if window < 1:
        raise ParameterError(f"window must be >= 1, got {window}")
    sums = np.cumsum(np.concatenate([[0.0], np.asarray(values, dtype=float)]))
    ends = np.arange(1, len(values) + 1)
    starts = np.maximum(ends - window, 0)
    return (sums[ends] - sums[starts]) / (ends - starts)


def plot_curves(runs: Sequence[Any], path: str | Path,
                limits: dict[str, float] | None = None, window: int = 8) -> Path:
    """Learning curves of the runs (each :data:`CURVES` key against training steps, each run's
    values smoothed by :func:`moving_average` over ``window`` logged points; mean and min-max
    band over the runs of an agent, one line per agent), one column per task (the runs'
    ``env_id``), the cost limit of a task in ``limits`` as a dashed line; saved as a PNG at
    ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(dict.fromkeys(r.env_id for r in runs))
    agents = list(dict.fromkeys(r.agent for r in runs))
    fig, axes = plt.subplots(len(CURVES), len(tasks), figsize=(5.5 * len(tasks), 6.5),
                             squeeze=False, sharex=True)
    for col, task in enumerate(tasks):
        for row, (key, label) in enumerate(CURVES):
            ax = axes[row][col]
            for agent in agents:
                curves = [c for c in (learning_curve(r, key) for r in runs
                                      if r.env_id == task and r.agent == agent) if c]
                if not curves:
                    continue
                n = min(len(c) for c in curves)
                steps = np.array([s for s, _ in curves[0][:n]])
                values = np.array([moving_average([v for _, v in c[:n]], window)
                                   for c in curves])
                line, = ax.plot(steps, values.mean(axis=0), label=agent)
                ax.fill_between(steps, values.min(axis=0), values.max(axis=0), alpha=0.2,
                                color=line.get_color())
            if key == CURVES[1][0] and limits and task in limits:
                ax.axhline(limits[task], color="k", ls="--", lw=1, label="cost limit")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(task.split("/")[-1])
            if row == len(CURVES) - 1:
                ax.set_xlabel("training steps")
    axes[-1][0].legend(fontsize=8)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
