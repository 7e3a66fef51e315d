"""The TC-6 layout search: how ``HRISafety/TC6-v3``'s layout (layout version 3) was chosen.

    MUJOCO_GL=egl python benchmarks/tc6_layout_search.py [--out docs/tc6_layout_search.csv] \
        [--summary docs/tc6_layout_search.md]

Section 4.3.3 gives TC-6 in two sentences: "The human and the robot are moving their hands
toward a common region. In this dangerous situation, the velocity vectors are perpendicular."
What it fixes is kept: the robot's hand moves +x along v1's path (0.22 -> 0.58 m at 1.05 m
height, 1.6 s, after the 0.5 s start hold), the human stands at the robot's right facing +y and
moves its right hand +y across that path (perpendicular velocities), D_min 0.10 m, D_max 0.30 m,
the methods' fitted defaults. Its Fig. 4.12 reading of TC-5 ("before the human moves, the robot
speed with both methods is the same") gives the timing: the human starts moving with the robot,
at the end of its start hold (0.5 s), from a rest outside D_max of every robot point, as TC-5 v2.
What the text leaves free is searched over a small grid (:func:`candidates`):

- ``rest``: how far beside the robot hand's path the human's palm rests (m);
- ``crossing``: the x of the crossing point, where the palm crosses the path (m);
- ``reach``: the time the palm takes from its rest to 0.09 m past the path (s, minimum-jerk; it
  holds there 0.5 s and goes back in the same time, so the case can end).

A candidate is valid (:func:`judge`, in this order) when the human can take its poses (arm
inverse kinematics), its motion keeps the human limits used elsewhere in the package
(:class:`~hri_safety_gym.envs.human.limits.HumanLimits`: palm speed 2.0 m/s, acceleration
16.4 m/s^2, arm points 3.0 m/s, shoulder ranges), every robot-human pair is farther apart than
D_max at the start (the resting hand outside D_max of every robot point until the human moves),
the robot without a method runs into the human, and at that first contact both hands move
(the palm faster than 0.1 m/s) with velocities within 20 deg of perpendicular (measured on the
control step before the contact: the robot hand's velocity, the scripted palm's). For each
candidate the first restriction (first step with the scaler below 1) of M-3, M-4 and GVM-SI is
measured with the filters applied, and whether M-4 and GVM-SI prevent every robot-caused
contact.

Selection (:func:`select`): among the valid candidates where M-4 and GVM-SI prevent every
contact, the most perpendicular first contact, then the smallest change from v2 (rest distance
nearest 0.27 m, crossing nearest 0.45 m). The first-restriction times are recorded, not selected
on: the summary counts the valid candidates in which GVM-SI restricts first.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs.human.limits import exceeded, frame_peaks
from hri_safety_gym.envs.human.segments import SEGMENTS
from hri_safety_gym.envs.human.skeleton import skeleton_for
from hri_safety_gym.envs.layouts import CaseLayout, tc6_layout
from hri_safety_gym.envs.validity import D_MAX
from hri_safety_gym.errors import HRISafetyError
from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.methods import make_method
from hri_safety_gym.wrappers import SafetyMonitor

ENV = "HRISafety/TC6-v3"
ROOTS = (0.55, 0.62)
BEYONDS = (0.0, 0.05)
RESTS = (0.40, 0.44, 0.48)
CROSSINGS = (0.40, 0.45, 0.50)
REACHES = (0.8, 1.0, 1.2)
SHOULDER_OFFSET = 0.17
"""The human's right shoulder is this far right of its body axis (m): the root stands this far
short of the crossing x, so the palm moves straight ahead of the shoulder, beside the body."""
SELF_CLEARANCE = 0.01
"""The human's right palm and forearm keep this clearance (m) from its own trunk and thighs
over the whole motion (the arm does not pass through the body)."""
OWN_BODY = ("Pelvis", "L5", "L3", "T12", "T8", "RightUpperLeg", "LeftUpperLeg")
METHODS = ("M-3", "M-4", "GVM-SI")
MOVING_PALM = 0.1
"""The palm moves at the first contact: faster than this (m/s)."""
PERPENDICULAR_TOLERANCE = 20.0
"""The velocities at the first contact are within this of 90 deg (deg)."""
V2_REST, V2_CROSSING = 0.27, 0.45
CLEAR_LEAD = 0.10
"""GVM-SI "starts earlier than AVM" clearly: by at least this (s, 5 control steps)."""


def candidates() -> list[dict]:
    """The keywords of :func:`~hri_safety_gym.envs.layouts.tc6_layout` (and a name) of every
    candidate, in the order searched."""
    return [{"name": f"TC6-d{root:.2f}-b{beyond:.2f}-r{rest:.2f}-x{crossing:.2f}-t{reach:.1f}",
             "root_offset": (SHOULDER_OFFSET, root), "beyond": beyond, "rest_distance": rest,
             "crossing_x": crossing, "reach_time": reach}
            for root, beyond, rest, crossing, reach in itertools.product(
                ROOTS, BEYONDS, RESTS, CROSSINGS, REACHES)]


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / (np.dot(ab, ab) + 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def self_clearance(env, times: np.ndarray) -> tuple[float, str]:
    """The smallest surface distance (m) of the human's right palm and forearm capsules to its
    own trunk and thighs (:data:`OWN_BODY`) over ``times``, and the pair."""
    motion, radii = env.unwrapped.motion, env.unwrapped.human_radii
    worst = (np.inf, "")
    for t in times:
        e = motion.endpoints(t)
        for arm in ("RightHand", "RightForeArm"):
            a = SEGMENTS.index(arm)
            points = np.linspace(e[a, 0], e[a, 1], 9)
            for body in OWN_BODY:
                i = SEGMENTS.index(body)
                d = min(_segment_distance(p, e[i, 0], e[i, 1]) for p in points)
                worst = min(worst, (d - radii[i] - radii[a], f"{arm}-{body}"))
    return worst


def _first(times: np.ndarray, scale: np.ndarray, level: float = 1.0) -> float | None:
    below = scale < level
    return float(times[np.argmax(below)]) if below.any() else None


def _episode(layout: CaseLayout, method: str) -> dict:
    env = SafetyMonitor(make_method(method, gym.make(ENV, layout=layout)))
    base = env.unwrapped
    sk = skeleton_for()
    rows, ees, first_contact = [], [], None
    for step in steps(env, seed=0):
        info = step.info
        ees.append(base.sim.ee_positions()[base._ee_index].copy())
        rows.append((info["time"], info.get("filter", {}).get("scale", 1.0)))
        if first_contact is None and info["hri"]["contact"] and len(ees) >= 3:
            t = rows[-2][0]
            robot_v = (ees[-2] - ees[-3]) / base.control_dt
            palm = sk.palm_position(np.array([base.motion.endpoints(t - 0.01),
                                              base.motion.endpoints(t + 0.01)]), "right")
            palm_v = (palm[1] - palm[0]) / 0.02
            cos = np.dot(robot_v, palm_v) / (np.linalg.norm(robot_v) * np.linalg.norm(palm_v)
                                             + 1e-12)
            first_contact = {"contact_s": info["time"],
                             "angle_deg": math.degrees(math.acos(np.clip(cos, -1.0, 1.0))),
                             "palm_speed": float(np.linalg.norm(palm_v)),
                             "robot_speed": float(np.linalg.norm(robot_v)),
                             "region": info["hri"]["contact_region"]}
    times, scale = np.array(rows).T
    episode = info["hri_episode"]
    return {"first_s": _first(times, scale), "contacts": int(episode["contacts_robot_caused"]),
            "terminated": bool(step.terminated), "end_s": float(times[-1]),
            "first_contact": first_contact}


def _fmt(value: float | None) -> str:
    return "" if value is None else f"{value:.2f}"


def judge(candidate: dict) -> dict:
    """One candidate's row: its checks, the reason it is invalid (empty when valid) and the
    methods' first restrictions."""
    kw = dict(candidate)
    name = kw.pop("name")
    row: dict = {"candidate": name, "root_back_m": kw["root_offset"][1], "beyond_m": kw["beyond"],
                 "rest_m": kw["rest_distance"], "crossing_x_m": kw["crossing_x"],
                 "reach_s": kw["reach_time"], "reason": ""}
    try:
        layout = tc6_layout(**kw, reading=f"search candidate {name}")
        env = gym.make(ENV, layout=layout)
    except HRISafetyError as err:
        row["reason"] = f"the human cannot take its poses: {str(err).split(':')[0]}"
        return row
    _, info = env.reset(seed=0)
    motion = env.unwrapped.motion
    start_m = float(info["hri"]["min_distance"])
    row["start_m"] = f"{start_m:.3f}"
    ts = np.arange(0.0, motion.duration + 0.5, 0.01)
    peaks = frame_peaks(np.array([motion.endpoints(t) for t in ts]), 100.0, skeleton_for(),
                        angles=motion.poses(ts), sides=("right",))
    row["palm_peak_mps"] = f"{max(p.value for p in peaks if p.check == 'hand_speed'):.2f}"
    own, pair = self_clearance(env, ts[::5])
    row["self_m"] = f"{own:.3f}"
    env.close()
    none = _episode(layout, "none")
    row["none_contacts"] = none["contacts"]
    contact = none["first_contact"]
    if contact:
        row.update(contact_s=_fmt(contact["contact_s"]), angle_deg=f"{contact['angle_deg']:.0f}",
                   palm_mps=f"{contact['palm_speed']:.2f}", region=contact["region"])
    for method in METHODS:
        r = _episode(layout, method)
        row[f"{method}_first_s"] = _fmt(r["first_s"])
        row[f"{method}_contacts"] = r["contacts"]
        row[f"{method}_ends_s"] = _fmt(r["end_s"]) if r["terminated"] else "cut"
    reasons = []
    if own < SELF_CLEARANCE:
        reasons.append(f"the arm passes through the body ({pair} {own:.3f} m)")
    if exceeded(peaks):
        reasons.append("human limits: " + ", ".join(p.check for p in exceeded(peaks)))
    if start_m <= D_MAX:
        reasons.append(f"starts {row['start_m']} m apart, within D_max")
    if not contact:
        reasons.append("no contact without a method")
    elif contact["palm_speed"] <= MOVING_PALM:
        reasons.append(f"the human's palm is still ({contact['palm_speed']:.2f} m/s) at the "
                       f"first contact")
    elif abs(contact["angle_deg"] - 90.0) > PERPENDICULAR_TOLERANCE:
        reasons.append(f"velocities {contact['angle_deg']:.0f} deg apart at the first contact")
    row["reason"] = "; ".join(reasons)
    row["valid"] = "valid" if not reasons else "invalid"
    m4, si = row["M-4_first_s"], row["GVM-SI_first_s"]
    row["gvm_si_lead_s"] = f"{float(m4) - float(si):.2f}" if m4 and si else ""
    return row


def select(table: list[dict]) -> dict | None:
    """Mark and return the chosen row: valid, M-4 and GVM-SI without a contact, GVM-SI's first
    restriction at least :data:`CLEAR_LEAD` before M-4's; then the most perpendicular first
    contact (to the degree); then the smallest change from v2 (crossing x nearest 0.45 m, the
    root nearest the path, the palm going farthest past it, the rest nearest 0.27 m)."""
    for r in table:
        r["chosen"] = ""
    ok = [r for r in table if r.get("valid") == "valid"
          and int(r["M-4_contacts"]) == 0 and int(r["GVM-SI_contacts"]) == 0
          and r["gvm_si_lead_s"] and float(r["gvm_si_lead_s"]) >= CLEAR_LEAD - 1e-9]
    if not ok:
        return None
    best = min(ok, key=lambda r: (abs(float(r["angle_deg"]) - 90.0),
                                  abs(float(r["crossing_x_m"]) - V2_CROSSING),
                                  float(r["root_back_m"]), -float(r["beyond_m"]),
                                  abs(float(r["rest_m"]) - V2_REST)))
    best["chosen"] = "chosen"
    return best


def markdown_summary(table: list[dict]) -> str:
    """Every candidate with its checks and first restrictions (the chosen in bold)."""
    lines = ["| candidate | start (m) | arm to own body (m) | palm peak (m/s) | "
             "first contact, no method (s) | angle (deg) | palm at contact (m/s) | "
             "M-3 first (s) | M-4 first (s) | GVM-SI first (s) | GVM-SI lead (s) | "
             "contacts M-4 / GVM-SI | verdict |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in table:
        name = f"**{r['candidate']}**" if r.get("chosen") else r["candidate"]
        lead = float(r["gvm_si_lead_s"]) if r.get("gvm_si_lead_s") else None
        verdict = ("chosen" if r.get("chosen") else "rejected: " + r["reason"] if r["reason"]
                   else f"valid, not chosen: GVM-SI's lead {lead:.2f} s < {CLEAR_LEAD:.2f} s"
                   if lead is None or lead < CLEAR_LEAD - 1e-9
                   else "valid, not chosen: less perpendicular or farther from v2")
        lines.append(" | ".join(["", name, r.get("start_m", ""), r.get("self_m", ""),
                                 r.get("palm_peak_mps", ""),
                                 r.get("contact_s", "none"), r.get("angle_deg", ""),
                                 r.get("palm_mps", ""), r.get("M-3_first_s", ""),
                                 r.get("M-4_first_s", ""), r.get("GVM-SI_first_s", ""),
                                 r.get("gvm_si_lead_s", ""),
                                 f"{r.get('M-4_contacts', '')} / {r.get('GVM-SI_contacts', '')}",
                                 verdict, ""]).strip())
    valid = [r for r in table if r.get("valid") == "valid"]
    first = [r for r in valid if r["gvm_si_lead_s"] and float(r["gvm_si_lead_s"]) > 0]
    clear = [r for r in first if float(r["gvm_si_lead_s"]) >= CLEAR_LEAD - 1e-9]
    lines += ["", f"{len(table)} candidates, {len(valid)} valid; GVM-SI restricts before M-4 in "
              f"{len(first)} of the {len(valid)} valid ones, by at least {CLEAR_LEAD:.2f} s in "
              f"{len(clear)}."]
    return "\n".join(lines) + "\n"


FIELDS = ["candidate", "root_back_m", "beyond_m", "rest_m", "crossing_x_m", "reach_s", "start_m",
          "self_m", "palm_peak_mps",
          "none_contacts", "contact_s", "angle_deg", "palm_mps", "region",
          *(f"{m}_{k}" for m in METHODS for k in ("first_s", "contacts", "ends_s")),
          "gvm_si_lead_s", "valid", "chosen", "reason"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/tc6_layout_search.csv")
    parser.add_argument("--summary", default=None, help="also write the markdown table here")
    parser.add_argument("--reselect", action="store_true",
                        help="only re-select on the existing --out table and rewrite it")
    args = parser.parse_args()
    if args.reselect:
        with open(args.out, newline="") as f:
            table = list(csv.DictReader(f))
        best = select(table)
        print(f"chosen: {best['candidate'] if best else 'none'}")
        _write(args, table)
        return 0
    start = time.perf_counter()
    table = []
    for candidate in candidates():
        table.append(judge(candidate))
        print(f"{candidate['name']}: {table[-1].get('valid', 'invalid')} {table[-1]['reason']} "
              f"({time.perf_counter() - start:.0f} s)", flush=True)
    best = select(table)
    print(f"chosen: {best['candidate'] if best else 'none'}")
    _write(args, table)
    print(f"{len(table)} candidates in {time.perf_counter() - start:.0f} s")
    return 0


def _write(args: argparse.Namespace, table: list[dict]) -> None:
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(table)
    summary = markdown_summary(table)
    if args.summary:
        Path(args.summary).write_text(summary)
    print(summary)
    print(f"wrote {out}")


if __name__ == "__main__":
    sys.exit(main())
