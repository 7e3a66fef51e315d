"""Safety and task-completion metrics of one episode, from per-step records (pure functions).

A record is one step's ``info["hri"]`` plus, when a safety filter ran, its scaler, binding pair
and fault (``info["filter"]``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hri_safety_gym.safety.avm import AVMParams
from hri_safety_gym.safety.iso15066 import REGION_LIMITS


@dataclass
class EpisodeRecorder:
    """Collects the per-step figures an episode summary needs (SI units).

    Call :meth:`record` with each step's ``info`` and :meth:`summary` at the end.
    """

    control_dt: float
    records: list[dict[str, Any]] = field(default_factory=list)

    def record(self, info: dict[str, Any]) -> None:
        """Keep the ``info["hri"]`` of one step, with the filter's scaler, binding pair, fault."""
        hri = dict(info["hri"])
        hri["time"] = info.get("time", np.nan)
        filt = info.get("filter") or {}
        hri["scale"] = filt.get("scale", 1.0)
        hri["binding_pair"] = filt.get("binding_pair")
        hri["fault"] = filt.get("fault")
        self.records.append(hri)

    def summary(self, terminated: bool, truncated: bool,
                avm: AVMParams | None = None) -> dict[str, Any]:
        """The episode metrics, see :func:`summarize`."""
        return summarize(self.records, self.control_dt, terminated, truncated, avm)


def exceeds_iso_limit(force: float, region: str | None) -> bool:
    """True if a contact force (N) is above the ISO/TS 15066 quasi-static limit of its region.

    The quasi-static limit (Table A.2) is the conservative one: a transient contact may reach
    twice that (except for skull, forehead and face). An unknown region counts as the skull's.
    """
    if force <= 0.0:
        return False
    limit = REGION_LIMITS.get(region or "skull_forehead", REGION_LIMITS["skull_forehead"])
    return force > limit.force


def summarize(records: Sequence[dict[str, Any]], control_dt: float, terminated: bool,
              truncated: bool, avm: AVMParams | None = None) -> dict[str, Any]:
    """Episode metrics from per-step records.

    Returns a dict with ``completion_time_s`` (simulated time at the end, s; the task's completion
    time when ``terminated``), ``task_progress``, ``terminated``, ``truncated``, ``steps``,
    ``contacts`` (steps with robot-human contact), ``contacts_robot_moving`` (the same while the
    robot moved), ``peak_contact_force_n`` (N) and its ``contact_region``,
    ``iso_limit_exceeded`` and ``iso_exceedance_steps`` (see :func:`exceeds_iso_limit`),
    ``min_distance_m`` (m), ``time_too_close_s`` / ``time_close_s`` (s with the minimum distance
    below D_min / between D_min and D_max of ``avm``), ``mean_ee_speed_mps`` /
    ``max_ee_speed_mps`` (m/s), ``mean_scale``, ``time_stopped_s`` (s with scaler 0),
    ``fault_steps``, ``binding_pair`` (the pair that bound most often, "robot|human") and
    ``binding_share`` (its share of the steps a filter restricted).
    """
    if not records:
        raise ValueError("summarize needs at least one step record")
    avm = avm or AVMParams()
    force = np.array([r["contact_force"] for r in records])
    peak = int(np.argmax(force))
    speeds = np.array([r["ee_speed"] for r in records])
    distance = np.array([r["min_distance"] for r in records])
    scale = np.array([r["scale"] for r in records])
    exceed = [exceeds_iso_limit(r["contact_force"], r["contact_region"]) for r in records]
    bindings = Counter("|".join(map(str, r["binding_pair"])) for r in records
                       if r["binding_pair"] is not None and r["scale"] < 1.0)
    restricted = int(np.sum(scale < 1.0))
    top, top_count = bindings.most_common(1)[0] if bindings else ("", 0)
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
        "iso_limit_exceeded": bool(any(exceed)),
        "iso_exceedance_steps": int(sum(exceed)),
        "min_distance_m": float(distance.min()),
        "time_too_close_s": float(np.sum(distance < avm.d_min) * control_dt),
        "time_close_s": float(np.sum((distance >= avm.d_min) & (distance < avm.d_max))
                              * control_dt),
        "mean_ee_speed_mps": float(speeds.mean()),
        "max_ee_speed_mps": float(speeds.max()),
        "mean_scale": float(scale.mean()),
        "time_stopped_s": float(np.sum(scale <= 0.0) * control_dt),
        "fault_steps": int(sum(r["fault"] is not None for r in records)),
        "binding_pair": top,
        "binding_share": top_count / restricted if restricted else 0.0,
    }
