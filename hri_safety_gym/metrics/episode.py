"""Safety and task-completion metrics of one episode, from the per-step ``info["hri"]`` records."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class EpisodeRecorder:
    """Collects the per-step figures an episode summary needs (SI units).

    Call :meth:`record` with each step's ``info`` and :meth:`summary` at the end.
    """

    control_dt: float
    records: list[dict[str, Any]] = field(default_factory=list)

    def record(self, info: dict[str, Any]) -> None:
        """Keep the ``info["hri"]`` of one step (and the filter scale when there is one)."""
        hri = dict(info["hri"])
        hri["time"] = info.get("time", np.nan)
        hri["scale"] = info.get("filter", {}).get("scale", 1.0)
        self.records.append(hri)

    def summary(self, terminated: bool, truncated: bool) -> dict[str, Any]:
        """The episode metrics, see :func:`summarize`."""
        return summarize(self.records, self.control_dt, terminated, truncated)


def summarize(records: Sequence[dict[str, Any]], control_dt: float, terminated: bool,
              truncated: bool) -> dict[str, Any]:
    """Episode metrics from per-step records.

    Returns a dict with ``completion_time_s`` (simulated time at the end, s; the task's completion
    time when ``terminated``), ``task_progress``, ``terminated``, ``truncated``, ``steps``,
    ``contacts`` (steps with robot-human contact), ``contacts_robot_moving`` (the same while the
    robot moved), ``peak_contact_force_n`` (N) and its ``contact_region``, ``min_distance_m`` (m)
    and ``mean_ee_speed_mps`` / ``max_ee_speed_mps`` (m/s), ``mean_scale``.
    """
    if not records:
        raise ValueError("summarize needs at least one step record")
    force = np.array([r["contact_force"] for r in records])
    peak = int(np.argmax(force))
    speeds = np.array([r["ee_speed"] for r in records])
    return {
        "completion_time_s": float(records[-1]["time"]),
        "task_progress": float(records[-1]["task_progress"]),
        "terminated": bool(terminated),
        "truncated": bool(truncated),
        "steps": len(records),
        "contacts": int(sum(r["contact"] for r in records)),
        "contacts_robot_moving": int(sum(r["robot_moving_at_contact"] for r in records)),
        "peak_contact_force_n": float(force[peak]),
        "contact_region": records[peak]["contact_region"] if force[peak] > 0 else "",
        "min_distance_m": float(min(r["min_distance"] for r in records)),
        "mean_ee_speed_mps": float(speeds.mean()),
        "max_ee_speed_mps": float(speeds.max()),
        "mean_scale": float(np.mean([r["scale"] for r in records])),
    }
