"""Run episodes of the scripted policy and collect one row of metrics per episode."""

from __future__ import annotations

import csv
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

from hri_safety_gym.baselines.policies import TrajectoryPolicy
from hri_safety_gym.metrics.episode import EpisodeRecorder

ROW_FIELDS = ("env", "method", "episode", "seed", "human", "sensor", "completion_time_s",
              "placements_done", "task_progress", "terminated", "truncated", "steps", "contacts",
              "contacts_robot_moving", "peak_contact_force_n", "contact_region", "min_distance_m",
              "mean_ee_speed_mps", "max_ee_speed_mps", "mean_scale", "wall_time_s",
              "realtime_factor")


def run_episode(env_id: str, seed: int, *, episode: int = 0, method: str = "none",
                **env_kwargs: Any) -> dict[str, Any]:
    """One episode of ``env_id`` driven by :class:`TrajectoryPolicy`; returns its metrics row."""
    env = gym.make(env_id, **env_kwargs)
    policy = TrajectoryPolicy(env)
    recorder = EpisodeRecorder(env.unwrapped.control_dt)
    start = time.perf_counter()
    obs, info = env.reset(seed=seed)
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        recorder.record(info)
    wall = time.perf_counter() - start
    row = recorder.summary(terminated, truncated)
    base = env.unwrapped
    env.close()
    row.update(env=env_id.split("/")[-1], method=method, episode=episode, seed=seed,
               human=base.human, sensor=base.sensor, wall_time_s=wall,
               placements_done=getattr(base.task, "placements_done", ""),
               realtime_factor=row["completion_time_s"] / wall if wall > 0 else float("nan"))
    return {k: row[k] for k in ROW_FIELDS}


def run_all(env_ids: Sequence[str], episodes: int, seed: int, out_csv: Path,
            progress: bool = True, **env_kwargs: Any) -> list[dict[str, Any]]:
    """Run ``episodes`` episodes of every env; append each row to ``out_csv`` as it finishes."""
    from tqdm.auto import tqdm

    jobs = [(env_id, ep) for env_id in env_ids for ep in range(episodes)]
    rows = []
    out_csv.parent.mkdir(parents=True, exist_ok=True)
    with out_csv.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=ROW_FIELDS)
        writer.writeheader()
        for env_id, ep in tqdm(jobs, desc="episodes", disable=not progress, unit="ep"):
            row = run_episode(env_id, seed + ep, episode=ep, **env_kwargs)
            writer.writerow(row)
            fh.flush()
            rows.append(row)
    return rows


def markdown_table(rows: Iterable[dict[str, Any]], columns: Sequence[str]) -> str:
    """Rows as a GitHub markdown table (floats with 3 decimals)."""
    def fmt(v: Any) -> str:
        return f"{v:.3f}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(fmt(r[c]) for c in columns) + " |" for r in rows]
    return "\n".join(lines)
