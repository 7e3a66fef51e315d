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
from scipy.signal import find_peaks

from hri_safety_gym.safety.avm import AVMParams
from hri_safety_gym.safety.iso15066 import REGION_LIMITS
from hri_safety_gym.safety.proximity import (
    NEAR_MISS_DISTANCE,
    NEAR_MISS_PROMINENCE,
    clearance_quantile,
)

_FAR = 1e9
"""A clearance (m) standing for "out of range" and for beyond the series' ends."""

MOVING_SPEED = 0.01
"""Speed (m/s) above which a contact point counts as moving into the other body (the env's
``ROBOT_CAUSED_SPEED``)."""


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
    """True if a contact force (N, MuJoCo's solver force) is above the ISO/TS 15066 quasi-static
    limit of its region.

    The quasi-static limit (Table A.2) is the conservative one: a transient contact may reach
    twice that (except for skull, forehead and face). An unknown region counts as the skull's.
    """
    if force <= 0.0:
        return False
    limit = REGION_LIMITS.get(region or "skull_forehead", REGION_LIMITS["skull_forehead"])
    return force > limit.force


def quasi_static_ratio(force: float, region: str | None) -> float:
    """A contact force (N, MuJoCo's solver force) over the ISO/TS 15066 quasi-static limit of
    its region (above 1: exceeded, :func:`exceeds_iso_limit`); an unknown region counts as the
    skull's."""
    limit = REGION_LIMITS.get(region or "skull_forehead", REGION_LIMITS["skull_forehead"])
    return max(float(force), 0.0) / limit.force


def _robot_caused(record: dict[str, Any]) -> bool:
    """The step's contact was the robot's doing (``robot_caused``); a record of an older trace
    without that key falls back to the speed-based ``robot_moving_at_contact``."""
    caused = record.get("robot_caused", record.get("robot_moving_at_contact", False))
    return bool(record["contact"]) and bool(caused)


def _robot_caused_at_closest(record: dict[str, Any]) -> bool:
    """The same at the step's deepest contact (``robot_caused_at_closest``; older traces: as
    :func:`_robot_caused`)."""
    if "robot_caused_at_closest" not in record:
        return _robot_caused(record)
    return bool(record["contact"]) and bool(record["robot_caused_at_closest"])


def assessment(record: dict[str, Any]) -> dict[str, Any] | None:
    """The step's ISO/TS 15066 transient assessment (``iso_transient``) if the step is the onset
    of a robot-caused contact, else None (the fixed-schema record has ``onset`` False; older
    traces have None)."""
    transient = record.get("iso_transient")
    if transient is None or not transient.get("onset", True):
        return None
    return transient


def _pair_name(pair: str | tuple) -> str:
    """A binding pair as "robot|human" (older traces hold a tuple)."""
    return pair if isinstance(pair, str) else "|".join(map(str, pair))


def energy_ratio(transient: dict[str, Any]) -> float:
    """Transfer energy over its ISO/TS 15066 limit of one transient assessment (``energy_j`` /
    ``energy_limit_j``); inf for energy into a region where no transient contact is permitted
    (a limit of 0: skull, forehead, face), 0 without energy."""
    energy, limit = float(transient["energy_j"]), float(transient["energy_limit_j"])
    if limit > 0.0:
        return energy / limit
    return float("inf") if energy > 0.0 else 0.0


def _own_speed(record: dict[str, Any]) -> float:
    """The robot's own speed into the human at a contact (m/s): the larger of the commanded
    and the servo-driven normal speed (``robot_normal_speed``, ``robot_driven_normal_speed``;
    traces without the driven one give the commanded one)."""
    return max(float(record["robot_normal_speed"]),
               float(record.get("robot_driven_normal_speed", 0.0)))


def contact_verdicts(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Who caused the contacts of an episode and the ISO/TS 15066 verdicts of the robot's.

    A contact step is robot-caused when the robot's commanded velocity at its contact point moves
    it into the human along the contact normal (``robot_caused``, set by the env); every other
    contact step is human-caused (the kinematic human pressing into the robot, whose solver
    forces are artefacts of a body that never yields). Only robot-caused contacts are judged:

    - a robot-caused step with a transient assessment (``iso_transient``, given by the env on the
      onset step of a robot-caused contact, ISO/TS 15066 Annex A) is judged by it;
    - every other robot-caused contact step (those after the onset, and an onset without an
      assessment, as in older traces) is judged quasi-statically: its solver force against the
      region's quasi-static limit (:func:`exceeds_iso_limit`).

    Returns ``contacts`` (contact steps), ``contacts_robot_caused``, ``contacts_human_caused``,
    ``contacts_robot_caused_closest`` (robot-caused at the deepest contact),
    ``actual_push_steps`` (contact steps where the robot's actual motion moves its contact point
    into the human faster than 0.01 m/s while the human does not approach faster than that: a
    servo springing back, a stale target; 0 for traces without ``robot_actual_normal_speed``),
    ``peak_contact_force_n`` (N, MuJoCo's solver force, peak over every contact step) and its
    ``contact_region``,
    ``peak_robot_caused_force_n`` (N, solver force, robot-caused steps only; 0 without),
    ``iso_transient_exceedances``, ``iso_quasi_static_exceedances``, their sum
    ``iso_exceedance_steps`` and ``iso_limit_exceeded`` (sum > 0),
    ``robot_speed_exceedances`` (robot-caused onsets where the robot's own speed into the
    human, commanded or servo-driven, :func:`_own_speed`, is above the permissible closing
    speed by itself: the human's approach did not make it), ``peak_relative_speed_mps``
    (m/s) and ``max_energy_ratio`` (see :func:`energy_ratio`) over the transient assessments
    (0 without), ``max_quasi_static_ratio`` (:func:`quasi_static_ratio`) over the robot-caused
    steps judged quasi-statically (0 without).
    """
    force = np.array([float(r["contact_force"]) for r in records])
    peak = int(np.argmax(force)) if len(force) else 0
    caused = [_robot_caused(r) for r in records]
    transient = [assessment(r) if c else None for r, c in zip(records, caused, strict=True)]
    transient_ex = sum(bool(t["exceeded"]) for t in transient if t is not None)
    quasi_static = [quasi_static_ratio(r["contact_force"], r["contact_region"])
                    for r, c, t in zip(records, caused, transient, strict=True)
                    if c and t is None]
    quasi_static_ex = sum(ratio > 1.0 for ratio in quasi_static)
    assessed = [t for t in transient if t is not None]
    own_speed_ex = sum(t is not None and _own_speed(r) > float(t["permissible_speed_mps"])
                       for r, t in zip(records, transient, strict=True))
    caused_force = [f for f, c in zip(force, caused, strict=True) if c]
    pushes = sum(bool(r["contact"]) and r.get("robot_actual_normal_speed", 0.0) > MOVING_SPEED
                 and r["human_normal_speed"] <= MOVING_SPEED for r in records)
    contacts = int(sum(bool(r["contact"]) for r in records))
    return {
        "contacts": contacts,
        "contacts_robot_caused": int(sum(caused)),
        "contacts_human_caused": contacts - int(sum(caused)),
        "contacts_robot_caused_closest": int(sum(_robot_caused_at_closest(r) for r in records)),
        "actual_push_steps": int(pushes),
        "peak_contact_force_n": float(force[peak]) if len(force) else 0.0,
        "contact_region": (records[peak]["contact_region"] or "")
        if len(force) and force[peak] > 0 else "",
        "peak_robot_caused_force_n": float(max(caused_force, default=0.0)),
        "iso_transient_exceedances": int(transient_ex),
        "iso_quasi_static_exceedances": int(quasi_static_ex),
        "robot_speed_exceedances": int(own_speed_ex),
        "iso_limit_exceeded": bool(transient_ex + quasi_static_ex),
        "iso_exceedance_steps": int(transient_ex + quasi_static_ex),
        "peak_relative_speed_mps": float(max((float(t["relative_speed_mps"]) for t in assessed),
                                             default=0.0)),
        "max_energy_ratio": float(max((energy_ratio(t) for t in assessed), default=0.0)),
        "max_quasi_static_ratio": float(max(quasi_static, default=0.0)),
    }


def local_minima(values: Sequence[float] | np.ndarray, below: float,
                 prominence: float = NEAR_MISS_PROMINENCE) -> np.ndarray:
    """Indices of the local minima of a series that are below ``below`` and stand out by at
    least ``prominence`` (same unit as the values): on each side, the series rises by that much
    above the minimum before it falls lower than it, or the series ends (before the first and
    after the last step it counts as rising without bound). A flat bottom counts once, at its
    first step. The minima and their prominences are :func:`scipy.signal.find_peaks`' peaks of
    the negated series.
    """
    d = np.asarray(values, dtype=float)
    if d.size == 0:
        return np.zeros(0, dtype=np.intp)
    finite = np.where(np.isfinite(d), d, _FAR)
    padded = np.concatenate([[-_FAR], -finite, [-_FAR]])
    _, props = find_peaks(padded, prominence=prominence, plateau_size=1)
    first = props["left_edges"] - 1
    return first[d[first] < below].astype(np.intp)


def proximity_metrics(records: Sequence[dict[str, Any]], control_dt: float,
                      near_miss_distance: float = NEAR_MISS_DISTANCE) -> dict[str, Any]:
    """The episode's proximity measures from the per-step ``min_distance``, ``ssm_margin`` and
    ``near_miss_energy_ratio`` (:mod:`hri_safety_gym.safety.proximity`; records of older traces
    without the last two count as never short of S_p and without near-miss energy).

    Returns ``clearance_p1_m`` / ``clearance_p5_m`` (the 1 % and 5 % quantiles of the step
    clearances, m, :func:`~hri_safety_gym.safety.proximity.clearance_quantile`; inf when fewer
    steps than that were within the 0.5 m measuring range), ``ssm_violation_time_s`` (s with the
    clearance below the protective separation distance S_p), ``ssm_max_shortfall_m`` (the
    largest ``S_p - clearance``, m; 0 without), ``near_miss_count`` (local minima of the
    clearance below ``near_miss_distance``, m, by at least
    :data:`~hri_safety_gym.safety.proximity.NEAR_MISS_PROMINENCE`, :func:`local_minima`) and
    ``near_miss_max_energy_ratio`` (the largest energy ratio at those minima; 0 without).
    """
    distance = np.array([r["min_distance"] for r in records], dtype=float)
    margin = np.array([r.get("ssm_margin", np.inf) for r in records], dtype=float)
    minima = local_minima(distance, near_miss_distance)
    ratios = [float(records[i].get("near_miss_energy_ratio", 0.0)) for i in minima]
    return {
        "clearance_p1_m": clearance_quantile(distance, 0.01),
        "clearance_p5_m": clearance_quantile(distance, 0.05),
        "ssm_violation_time_s": float(np.sum(margin < 0.0) * control_dt),
        "ssm_max_shortfall_m": float(max(-margin.min(initial=np.inf), 0.0)),
        "near_miss_count": int(minima.size),
        "near_miss_max_energy_ratio": float(max(ratios, default=0.0)),
    }


def summarize(records: Sequence[dict[str, Any]], control_dt: float, terminated: bool,
              truncated: bool, avm: AVMParams | None = None) -> dict[str, Any]:
    """Episode metrics from per-step records.

    Returns a dict with ``completion_time_s`` (simulated time at the end, s; the task's completion
    time when ``terminated``), ``task_progress``, ``terminated``, ``truncated``, ``steps``,
    the contact counts, forces and ISO/TS 15066 verdicts of :func:`contact_verdicts`
    (``contacts``, ``contacts_robot_caused``, ``contacts_human_caused``,
    ``contacts_robot_caused_closest``, ``peak_contact_force_n`` (MuJoCo's solver force, N) and
    its ``contact_region``, ``peak_robot_caused_force_n``, ``iso_transient_exceedances``,
    ``iso_quasi_static_exceedances``, ``iso_limit_exceeded`` and ``iso_exceedance_steps``
    (robot-caused contacts only), ``peak_relative_speed_mps``, ``max_energy_ratio``),
    ``min_distance_m`` (m), ``time_too_close_s`` / ``time_close_s`` (s with the minimum distance
    below D_min / between D_min and D_max of ``avm``), ``mean_ee_speed_mps`` /
    ``max_ee_speed_mps`` (m/s), ``mean_scale``, ``time_stopped_s`` (s with scaler 0),
    ``fault_steps``, ``binding_pair`` (the pair that bound most often, "robot|human"),
    ``binding_share`` (its share of the steps a filter restricted) and the proximity measures
    of :func:`proximity_metrics` (clearance quantiles, SSM violation time and shortfall,
    near misses).
    """
    if not records:
        raise ValueError("summarize needs at least one step record")
    avm = avm or AVMParams()
    speeds = np.array([r["ee_speed"] for r in records])
    distance = np.array([r["min_distance"] for r in records])
    scale = np.array([r["scale"] for r in records])
    bindings = Counter(_pair_name(r["binding_pair"]) for r in records
                       if r["binding_pair"] and r["scale"] < 1.0)
    restricted = int(np.sum(scale < 1.0))
    top, top_count = bindings.most_common(1)[0] if bindings else ("", 0)
    return {
        "completion_time_s": float(records[-1]["time"]),
        "task_progress": float(records[-1]["task_progress"]),
        "terminated": bool(terminated),
        "truncated": bool(truncated),
        "steps": len(records),
        **contact_verdicts(records),
        "min_distance_m": float(distance.min()),
        "time_too_close_s": float(np.sum(distance < avm.d_min) * control_dt),
        "time_close_s": float(np.sum((distance >= avm.d_min) & (distance < avm.d_max))
                              * control_dt),
        "mean_ee_speed_mps": float(speeds.mean()),
        "max_ee_speed_mps": float(speeds.max()),
        "mean_scale": float(scale.mean()),
        "time_stopped_s": float(np.sum(scale <= 0.0) * control_dt),
        "fault_steps": int(sum(bool(r["fault"]) for r in records)),
        "binding_pair": top,
        "binding_share": top_count / restricted if restricted else 0.0,
        **proximity_metrics(records, control_dt),
    }
