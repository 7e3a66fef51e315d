"""The step ``info`` of the ``HRISafety/*`` envs: one fixed schema, and its light form.

Every key is present on every step with one type and shape (no ``None``, no keys that come and
go), so Gymnasium's vector envs can merge the infos of several envs (``gym.make_vec``,
``AsyncVectorEnv``) whatever happens in each. Absent values have a fixed stand-in: 0.0 for a
figure of an event that did not happen (flagged by its ``bool``), inf for a distance that was
not measured, ``""`` for a name, ``False`` for a flag (no NaN: Gymnasium's ``check_env``
compares infos for equality). :data:`INFO_SCHEMA` is the table the docs
print and the tests check every step against.

``info="light"`` keeps ``cost``, ``time``, the reward terms and :data:`SAFETY_FIGURES` as one
flat float array (``info["safety"]``), for training loops that need no more.
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import Any

import numpy as np

INFO_KINDS = ("full", "light", "v2")
"""``info=`` choices: "full" (:data:`INFO_SCHEMA`), "light" (:func:`light_info`) or "v2" (the
ids up to v2: ``None`` where a value is absent, ``iso_transient`` only at an onset)."""

TRANSIENT_FIELDS: dict[str, tuple[type, str]] = {
    "onset": (bool, "this step is the onset of a robot-caused contact (the assessment is set)"),
    "region": (str, "ISO/TS 15066 body region hit"),
    "relative_speed_mps": (float, "closing speed judged (m/s), see docs/safety.md"),
    "permissible_speed_mps": (float, "Annex A permissible closing speed (m/s)"),
    "energy_j": (float, "transferred energy mu v^2 / 2 (J)"),
    "energy_limit_j": (float, "Annex A energy limit F_t^2 / (2 k) (J)"),
    "energy_ratio": (float, "energy over its limit (inf where no transient contact is allowed)"),
    "robot_effective_mass_kg": (float, "robot's effective mass along the normal (kg)"),
    "human_effective_mass_kg": (float, "body region's effective mass, Table A.3 (kg)"),
    "exceeded": (bool, "the transient limit is exceeded"),
}
"""The fields of ``info["hri"]["iso_transient"]``: set at the onset of a robot-caused contact,
0.0 / "" / False on every other step."""

HRI_FIELDS: dict[str, tuple[type, str]] = {
    "min_distance": (float, "signed surface clearance of the closest pair (m; inf beyond 0.5 m)"),
    "closest_robot_geom": (str, "robot geom of the closest pair (\"\" beyond 0.5 m)"),
    "closest_segment": (str, "human segment of the closest pair (\"\" beyond 0.5 m)"),
    "contact": (bool, "a robot-human contact was active in the step"),
    "contact_force": (float, "peak normal force (N, MuJoCo's solver force against the "
                             "kinematic human: not a body force)"),
    "contact_region": (str, "ISO/TS 15066 region of the peak contact (\"\" without contact)"),
    "robot_caused": (bool, "the robot moved a contact point into the human faster than "
                           "0.01 m/s, by its command or the motion its servos drive"),
    "robot_caused_at_closest": (bool, "the same at the deepest contact"),
    "robot_normal_speed": (float, "commanded speed of the attributed contact point into the "
                                  "human (m/s; 0 without contact)"),
    "robot_actual_normal_speed": (float, "actual speed n . J qvel of that point (m/s; 0 "
                                         "without contact)"),
    "robot_driven_normal_speed": (float, "the part of the actual speed the robot's servos "
                                         "drive (m/s; 0 without contact)"),
    "human_normal_speed": (float, "speed of the human's surface there toward the robot (m/s)"),
    "iso_transient": (dict, "the Annex A assessment at a robot-caused onset "
                            "(:data:`TRANSIENT_FIELDS`)"),
    "robot_moving_at_contact": (bool, "in contact while the command moves some robot point "
                                      "faster than 0.01 m/s"),
    "ee_speed": (float, "speed of the task's end-effector (m/s)"),
    "task_progress": (float, "fraction of the task done"),
    "ssm_robot_speed": (float, "the robot's actual speed toward the human at the closest pair, "
                               "n . J qvel (m/s, negative away; 0 beyond 0.5 m)"),
    "ssm_human_speed": (float, "the human's speed toward the robot at the closest pair (m/s, "
                               "negative away; 0 beyond 0.5 m)"),
    "ssm_separation": (float, "ISO/TS 15066 protective separation distance S_p from those "
                              "speeds (m; 0 beyond 0.5 m), see docs/evaluation.md"),
    "ssm_margin": (float, "min_distance - S_p (m; negative: closer than S_p; inf beyond "
                          "0.5 m)"),
    "near_miss_closing_speed": (float, "closing speed a contact at the closest pair would have "
                                       "(m/s; 0 at or beyond D_min 0.10 m)"),
    "near_miss_energy_ratio": (float, "Annex A transient energy ratio of that contact (0 at or "
                                      "beyond D_min 0.10 m; inf into the head)"),
}
"""The fields of ``info["hri"]``."""

INFO_SCHEMA: dict[str, tuple[type, str]] = {
    "hri": (dict, "the safety figures of the step (:data:`HRI_FIELDS`)"),
    "cost": (float, "1.0 on a step with a robot-caused contact, else 0.0 (Safety-Gymnasium)"),
    "cost_contact_force": (float, "the step's peak contact force (N, solver force)"),
    "time": (float, "simulated time (s)"),
}
"""The top-level keys of a full ``info`` (plus ``reward_<term>`` floats on steps, one per
reward term, and ``info["filter"]`` from a filter wrapper)."""

SAFETY_FIGURES = ("min_distance", "contact", "contact_force", "robot_caused",
                  "robot_normal_speed", "robot_actual_normal_speed",
                  "robot_driven_normal_speed", "human_normal_speed",
                  "transient_onset", "transient_energy_ratio", "transient_exceeded", "ee_speed",
                  "task_progress", "ssm_margin", "near_miss_energy_ratio")
"""The entries of ``info["safety"]`` with ``info="light"``, in order (flags as 0.0 / 1.0)."""


NO_TRANSIENT: MappingProxyType[str, Any] = MappingProxyType(
    {name: (False if kind is bool else "" if kind is str else 0.0)
     for name, (kind, _) in TRANSIENT_FIELDS.items()})
"""The ``iso_transient`` record of a step without a robot-caused onset (read-only; an info
gets a copy)."""


def transient_record(assessment: dict[str, Any]) -> dict[str, Any]:
    """The ``iso_transient`` record of an onset from a :class:`~hri_safety_gym.safety.
    iso15066.TransientContact` as a dict."""
    limit = float(assessment["energy_limit_j"])
    energy = float(assessment["energy_j"])
    ratio = energy / limit if limit > 0 else (math.inf if energy > 0 else 0.0)
    return {**NO_TRANSIENT, **assessment, "onset": True, "energy_ratio": ratio}


def light_info(full: dict[str, Any]) -> dict[str, Any]:
    """The light form of a full ``info``: its top-level scalars and reward terms, and
    :data:`SAFETY_FIGURES` as ``info["safety"]`` (float64 array)."""
    hri = full["hri"]
    transient = hri["iso_transient"]
    values = {**hri, "transient_onset": transient["onset"],
              "transient_energy_ratio": transient["energy_ratio"],
              "transient_exceeded": transient["exceeded"]}
    light = {key: value for key, value in full.items() if key != "hri"}
    light["safety"] = np.array([float(values[name]) for name in SAFETY_FIGURES])
    return light


def schema_errors(info: dict[str, Any]) -> list[str]:
    """What in a full ``info`` breaks :data:`INFO_SCHEMA` (empty when it conforms)."""
    errors = []
    for table, where, record in ((INFO_SCHEMA, "info", info),
                                 (HRI_FIELDS, "info['hri']", info.get("hri", {})),
                                 (TRANSIENT_FIELDS, "info['hri']['iso_transient']",
                                  info.get("hri", {}).get("iso_transient", {}))):
        for name, (kind, _) in table.items():
            if name not in record:
                errors.append(f"{where} has no {name!r}")
            elif not isinstance(record[name], kind) or (kind is float
                                                        and isinstance(record[name], bool)):
                errors.append(f"{where}[{name!r}] is {type(record[name]).__name__}, "
                              f"not {kind.__name__}")
        extra = set(record) - set(table)
        if table is not INFO_SCHEMA and extra:
            errors.append(f"{where} has keys outside the schema: {sorted(extra)}")
    return errors
