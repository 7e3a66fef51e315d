"""The layout search: how the v2 setups (``HRISafety/Setup*-v2``) were chosen.

    MUJOCO_GL=egl python benchmarks/layout_search.py [--setups 1-8] [--per-setup 4] \
        [--seeds 0,1] [--placements 10] [--workers 1] [--out docs/layout_search.csv]

Fig. 3.16 (the poses of the eight setups) is not in the dissertation's text. What the text gives
is kept fixed: right-feet separations (0.76, 0.76, 0.78 x 4, 0.49, 0.67 m), relative
orientations, table height, target plane, the robot's targets and the box/target clearance. What
it leaves free is searched, openly, within the reading of each setup's words:

- ``bearing``: the direction from the robot's right foot to the human's right foot, within a
  window that keeps the text's placement (in front for "facing each other" and the rotated
  setups, beside for "same direction", behind for "back to back", on the robot's right for
  "one to the right of the other");
- ``arm``: which of the human's arms moves the balls;
- ``offset``: a shift of the box arc in the human's frame;
- ``idle``: the idle arm's rest pose (hanging plumb, abducted away from the body, or folded with
  the forearm up in front of the chest).

Stage 1 (every candidate, cheap): the static validity checks of
:mod:`hri_safety_gym.envs.validity` (home clearance >= D_min + 0.05 m over the human's cycle,
idle limbs never the closest to the robot's working arm within D_max, working hand within D_max
of the working arm) on one compiled scene per setup, the human's motion rebuilt per candidate.
Candidates the human cannot perform (boxes out of reach) or whose boxes come within 0.15 m of a
robot target are rejected with the reason.

Stage 2 (the ``--per-setup`` valid candidates with the most interaction): short episodes
(``--placements`` placements, time limit scaled from 400 s, ``--seeds``) of M-1, M-2, M-3 and M-4
with the scripted human, and the dissertation's qualitative claims (section 3.4.1, Fig. 3.25)
scored per setup:

- ``m1_slowest``: M-1's mean time is the largest;
- ``m2_not_faster``: M-2's mean time >= M-3's;
- ``m3_faster_m4`` (setups 1, 2, 6, 8): M-3's mean + std < M-4's mean - std;
- ``asymmetry`` (setup 7): M-3's and M-4's mean + std < M-2's mean - std;
- ``complete``: M-2, M-3 and M-4 finish within the time limit.

The chosen candidate of a setup (:func:`select`) has the most claims holding. M-1 being cut at
400 s "in some robot configurations" is a claim over all setups: while M-1 is cut in every chosen
setup, the first setup with an equally good candidate in which M-1 finishes takes it. Remaining
ties go to the most interaction (the largest share of the samples with the working hand within
D_max of the robot's working arm), then to the smallest change of bearing from v1. Nothing else
is fitted: not GVM-SI, not Withdrawal, not the times themselves. Setups without a valid
candidate get a second pass (``--wide``: wider bearing windows and box shifts); the runs' tables
are merged and re-selected with ``--summary``. Every candidate and its outcome go to the
CSV table (``docs/layout_search.csv``), the chosen ones marked.

Setup 7 pass (``--setup7``, its table ``docs/setup7_search.csv``): setup 7's claim, the
asymmetry, held for none of the first and wide passes' candidates. This pass searches what the
text leaves free there once more, wider: every bearing that keeps "back to back" (110..250 deg,
the human's root at least 0.17 m behind the robot's, both facing away), either arm, box-arc
shifts from ahead of the human to beside and behind its body, toward the robot or away from
it (``SETUP7_OFFSETS``), and the idle poses, a wider abduction among them. It runs on the
latest id (``HRISafety/Setup7-v3``), scores the valid candidates with the most interaction
(up to ``--per-setup``) with the same claims and the asymmetry margin ``asym_margin_s``
(M-2's mean - std minus the larger of M-3's and M-4's mean + std; the claim holds when it is
positive), and runs the full
protocol (``--full-protocol N``: 30 placements, 400 s, seeds 0..9, M-1..M-4, scripted human)
for the ``N`` best by (claims, margin), where the claims are judged again with the sample std
as ``--claims`` judges a ``results.csv``. Nothing is chosen by the pass itself. The fine pass
(``--setup7 fine --append``) adds a finer grid around the coarse pass's best. ``--explain
BEARING,ARM,X,Y`` tallies where M-2, M-3 and M-4 slow the robot in one candidate (seed 0), next
to two references: the V_safe cap alone on every robot point, and M-2 over every pair.

    MUJOCO_GL=egl python benchmarks/layout_search.py --setup7 --per-setup 80 --full-protocol 3 \
        --out docs/setup7_search.csv
    MUJOCO_GL=egl python benchmarks/layout_search.py --setup7 fine --per-setup 80 \
        --full-protocol 3 --out docs/setup7_search.csv --append

Setup 3 pass (``--setup3``, its table ``docs/setup3_search.csv``): with the layout of the first
pass M-4+Withdrawal is cut at 400 s in every episode of setup 3 (the robot's target 3 lies within
Withdrawal's engage distance of the human for most of its cycle, and no parking position helps:
``benchmarks/parking_search.py``). This pass refits what the text leaves free in setup 3, with
"M-4+Withdrawal completes setup 3" added, openly, to the claims the layout is fitted to. Kept
from the text: the 0.78 m right-feet separation, "in front of the robot but rotated 45 degrees
to the left" (the human's yaw 225 deg), the table, the robot's targets, D_min, D_max, V_safe,
F_rec, AVM's and Withdrawal's parameters (eq. 3.5-3.7) and the metronome. Searched, on the
latest id (``HRISafety/Setup3-v3``): the bearings of the wide window (``SETUP3_WINDOW``, -70..+30
deg: in front of the robot), either arm, the wide pass's box-arc shifts (``WIDE_OFFSETS``) and
the idle poses.

- Stage 1: the same validity checks as the other passes; recorded with them (not a check):
  ``exposure``, the largest share of the human's cycle (4 s at 50 Hz) during which the robot's
  end-effector, standing at one of its five targets, is within Withdrawal's engage distance
  (0.15 m, the wrapper's measure: the point's clearance to the human's capsules) of the human,
  and that target (``exposed_target``, 1..5).
- Stage 2 (screen, the ``--per-setup`` valid candidates with the most interaction, as the
  other passes): M-4+Withdrawal, 30 placements, scripted human, seeds 0..9, each episode cut at
  ``--screen-cap`` s (150), the candidate stopped at its first episode that does not complete;
  the candidates that complete all ten get the short runs of M-1..M-4 and setup 3's claims
  (``m1_slowest``, ``m2_not_faster``, ``complete``).
- Stage 3 (``--full-protocol N``): the full protocol (30 placements, 400 s, seeds 0..9,
  scripted human) of M-1..M-4, GVM-SI and M-4+Withdrawal for the ``N`` screened candidates with
  the most claims, then the most interaction.

Criterion (:func:`select_setup3`), fixed before the runs: a candidate qualifies when, on the
full protocol, M-4+Withdrawal completes 10 of 10; M-1 is the slowest of M-1..M-4; M-2 is not
faster than M-3; M-2, M-3, M-4 and GVM-SI complete 10 of 10; no episode has a robot-caused
contact; and none of the M-2, M-3, M-4 and GVM-SI rows is slower than the shipped layout's row
by more than its spread (mean > shipped mean + shipped sample std: :data:`SETUP3_FIRST_ROWS`,
or a ``results.csv`` given as ``--reference``). Among the qualifying ones: the most interaction
(``near_share``), then the smallest change of bearing, then of box shift, from the shipped
layout. None qualifying: the layout stays. ``--setup3 --more-full N`` runs stage 3 for the next
``N`` screened candidates of an existing ``--out`` table and re-selects (``0``: re-select only,
writing every valid candidate's outcome into its ``reason``).

    MUJOCO_GL=egl python benchmarks/layout_search.py --setup3 --per-setup 40 --full-protocol 4 \
        --out docs/setup3_search.csv
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs import LATEST
from hri_safety_gym.envs.layouts import (
    MIN_BOX_TARGET_CLEARANCE,
    ROBOT_TARGETS,
    SETUPS,
    SETUPS_V2,
)
from hri_safety_gym.envs.validity import check_setup
from hri_safety_gym.errors import HRISafetyError
from hri_safety_gym.safety import WithdrawalParams
from hri_safety_gym.wrappers import read_safety_state

METHODS = ("M-1", "M-2", "M-3", "M-4")
FULL_TIME_LIMIT = 400.0
FULL_PLACEMENTS = 30

_D = math.radians
WINDOWS = {  # bearing window (deg) of each setup: where its words put the human
    1: (-120, -60, 10),   # same direction, beside the robot on its right (its targets' side)
    2: (-20, 30, 10),     # facing each other: in front
    3: (-60, 20, 10),     # in front, turned 45 deg left
    4: (-30, 50, 10),     # in front, turned 45 deg right
    5: (-40, 40, 10),     # in front, turned 90 deg left
    6: (-40, 40, 10),     # in front, turned 90 deg right
    7: (150, 210, 10),    # back to back: behind
    8: (-110, -30, 10),   # opposite directions, the human to the robot's right
}
OFFSETS = tuple((x, y) for x in (-0.08, 0.0, 0.08) for y in (-0.10, -0.05, 0.0, 0.05, 0.10))
"""Box-arc shifts (x ahead, y left; m) in the human's frame."""
WIDE_OFFSETS = tuple((x, y) for x in (-0.12, -0.06, 0.0, 0.06, 0.12)
                     for y in (-0.20, -0.15, -0.10, -0.05, 0.0, 0.05, 0.10, 0.15, 0.20))
"""The second pass's shifts (``--wide``), for setups without a valid candidate in the first."""
WIDE_WINDOWS = {2: (-45, 45, 10), 3: (-70, 30, 10), 4: (-40, 70, 10), 6: (-60, 60, 10),
                7: (130, 230, 10), 8: (-130, -10, 10)}
"""The second pass's bearing windows (deg): wider, still where the words put the human."""
SETUP7_WINDOW = (110, 250, 10)
"""The setup 7 pass's bearings (deg): every one that keeps the human behind the robot, back to
back (its root 0.17..0.49 m behind the robot's)."""
SETUP7_OFFSETS = tuple((x, y) for x in (-0.48, -0.36, -0.24, -0.12, 0.0, 0.12)
                       for y in (-0.30, -0.15, 0.0, 0.15, 0.30))
"""The setup 7 pass's box-arc shifts (x ahead, y left; m): from 0.12 m farther ahead of the
human to beside its body (x -0.24..-0.36, the arc 0.28..0.34 m ahead without a shift) and
behind it (x -0.48), i.e. toward the robot, and 0.30 m to either side."""
SETUP7_FINE_WINDOW = (215, 255, 5)
"""The fine setup 7 pass's bearings (deg), around the coarse pass's best candidates."""
SETUP7_FINE_OFFSETS = tuple((x, y) for x in (-0.45, -0.42, -0.39, -0.36, -0.33, -0.30)
                            for y in (-0.10, -0.05, 0.0, 0.05, 0.10))
"""The fine setup 7 pass's box-arc shifts (m): the arc beside the human's body, where the
coarse pass's candidates came closest to the asymmetry (0.03 and 0.05 m steps)."""
SETUP3_WINDOW = WIDE_WINDOWS[3]
"""The setup 3 pass's bearings (deg): the wide window, in front of the robot."""
SETUP3_METHODS = (*METHODS, "GVM-SI", "M-4+Withdrawal")
"""The methods of the setup 3 pass's full protocol: those of the results table's setup 3 rows
that a layout changes (the reference ``none`` runs without the human)."""
SETUP3_SPREAD_ROWS = ("M-2", "M-3", "M-4", "GVM-SI")
"""The rows that must not be slower than the shipped layout's by more than their spread."""
SETUP3_FIRST_ROWS = {"M-2": (48.462, 5.204), "M-3": (44.672, 4.256), "M-4": (52.254, 5.001),
                     "GVM-SI": (59.852, 6.848)}
"""The shipped layout's (the first pass's, ``HRISafety/Setup3-v2``'s) setup 3 rows on the full
protocol of the v3 ids, mean and sample std (s), as ``docs/results/scripted/results.csv`` held
them when the pass ran: the default ``--reference``."""
WITHDRAWAL = "M-4+Withdrawal"
SCREEN_SEEDS = tuple(range(10))
"""The seeds of the setup 3 pass's Withdrawal screen (the full protocol's)."""
PASS_CODES = {"first": "o", "wide": "w", "setup7": "s", "setup7-fine": "f", "setup3": "t"}
"""The letter of each pass in its candidates' names."""


def idle_poses(idle_side: str, wider: bool = False) -> dict[str, tuple[tuple[str, float], ...]]:
    """The idle arm's rest poses searched (rad over the rest pose), in the order tried; with
    ``wider`` (the setup 7 pass) also abducted 0.70 rad."""
    poses = {"plumb": (),
             "abducted": ((f"{idle_side}_shoulder_abduction", 0.35),),
             "folded": ((f"{idle_side}_shoulder_flexion", 0.2),
                        (f"{idle_side}_elbow_flexion", 2.0))}
    if wider:
        poses["abducted_wide"] = ((f"{idle_side}_shoulder_abduction", 0.70),)
    return poses


def pass_grid(setup: int, pass_name: str) -> tuple[tuple[int, int, int], tuple]:
    """The bearing window (deg: low, high, step) and box-arc shifts (m) of one pass."""
    if pass_name == "setup7":
        return SETUP7_WINDOW, SETUP7_OFFSETS
    if pass_name == "setup7-fine":
        return SETUP7_FINE_WINDOW, SETUP7_FINE_OFFSETS
    if pass_name == "setup3":
        return SETUP3_WINDOW, WIDE_OFFSETS
    if pass_name == "wide":
        return WIDE_WINDOWS.get(setup, WINDOWS[setup]), WIDE_OFFSETS
    return WINDOWS[setup], OFFSETS


def _row(setup: int, name: str, bearing: int, arm: str, offset, idle: str) -> dict:
    return {"setup": setup, "candidate": name, "bearing_deg": bearing, "arm": arm,
            "offset": f"({offset[0]:+.2f}, {offset[1]:+.2f})", "idle": idle, "static": "",
            "home_m": "", "idle_m": "", "reach_m": "", "near_share": "", "reason": ""}


def static_stage(setup: int, pass_name: str = "first") -> list[dict]:
    """Stage 1 rows of one setup: every (bearing, arm, offset) with the idle arm plumb; the
    other idle poses are tried, in order, only where the idle arm is what fails."""
    latest = pass_name == "setup3"  # the setup 3 pass: the latest id, the first pass's layout
    v1 = (SETUPS_V2 if latest else SETUPS)[setup - 1]
    env = gym.make(f"HRISafety/Setup{setup}-v{LATEST[f'Setup{setup}'] if latest else 1}")
    env.reset(seed=0)
    base = env.unwrapped
    radii = read_safety_state(env).human_radii
    (lo, hi, step), offsets = pass_grid(setup, pass_name)
    code = PASS_CODES[pass_name]
    rows = []
    for bearing in range(lo, hi + 1, step):
        for arm in ("right", "left"):
            idle_side = "left" if arm == "right" else "right"
            idle_segments = tuple(f"{idle_side.capitalize()}{s}"
                                  for s in ("UpperArm", "ForeArm", "Hand"))
            for k, offset in enumerate(offsets):
                for idle, pose in idle_poses(idle_side, pass_name.startswith("setup7")).items():
                    name = f"S{setup}-b{bearing:+d}-{arm[0]}-{code}{k}-{idle}"
                    row = _row(setup, name, bearing, arm, offset, idle)
                    rows.append(row)
                    try:
                        lay = replace(v1, bearing=_D(bearing), moving_arms=(arm,),
                                      boxes_offset=offset, idle_pose=pose,
                                      reading=f"search candidate {name}")
                    except HRISafetyError as err:
                        row["reason"] = f"invalid: {err}"
                        break
                    gaps = np.linalg.norm(lay.boxes[:, None, :2] - lay.targets[None, :, :2],
                                          axis=-1)
                    if gaps.min() < MIN_BOX_TARGET_CLEARANCE:
                        row["reason"] = f"a box {gaps.min():.3f} m from a target (< 0.15)"
                        break
                    base.layout = lay
                    try:
                        base.motion = base._make_motion()
                    except HRISafetyError as err:
                        row["reason"] = f"the human cannot do the task: {str(err)[:90]}"
                        break
                    v = check_setup(env, name, reset=False, stop_early=True)
                    figures = {c.name: f"{c.value:.3f}" for c in v.checks}
                    failed = [c for c in v.checks if not c.holds]
                    row.update(home_m=figures.get("home", ""), idle_m=figures.get("idle", ""),
                               reach_m=figures.get("reach", ""),
                               near_share="" if np.isnan(v.near_share)
                               else f"{v.near_share:.3f}",
                               static="valid" if not failed else "invalid",
                               reason="; ".join(f"{c.name}: {c.detail or c.bound}"
                                                for c in failed))
                    row["_layout"] = lay
                    if latest and not failed:
                        share, target = target_exposure(base.motion, radii)
                        row.update(exposure=f"{share:.3f}", exposed_target=target)
                    if not failed or not any(seg in c.detail for c in failed
                                             for seg in idle_segments):
                        break  # valid, or failing for another reason than the idle arm
    env.close()
    return rows


def target_exposure(motion, radii: np.ndarray, period: float = 4.0,
                    distance: float = WithdrawalParams().engage_distance) -> tuple[float, int]:
    """The largest share of one cycle of ``motion`` (``period`` s at 50 Hz) during which the
    robot's end-effector point at one of its targets is within ``distance`` (m; Withdrawal's
    engage distance) of the human (clearance to the capsules of ``radii``, m, as the Withdrawal
    wrapper measures it), and that target (1..5)."""
    points = ROBOT_TARGETS[:, None, :]
    near = []
    for t in np.arange(0.0, getattr(motion, "repeat_period", None) or period, 0.02):
        ends = motion.endpoints(float(t))
        a, ab = ends[:, 0], ends[:, 1] - ends[:, 0]
        u = np.clip(np.einsum("kij,ij->ki", points - a, ab)
                    / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
        axis = np.linalg.norm(points - (a + u[..., None] * ab), axis=-1)
        near.append((axis - radii).min(axis=1) <= distance)
    share = np.mean(near, axis=0)
    return float(share.max()), int(share.argmax()) + 1


def _episode(args: tuple) -> dict:
    """One short or full episode of a candidate: (setup, candidate, layout, method, seed,
    placements, id version[, time limit s]); the time limit scales with the placements (400 s
    for 30) unless given."""
    from hri_safety_gym.evaluation import runner

    setup, name, lay, method, seed, placements, version = args[:7]
    limit = args[7] if len(args) > 7 else FULL_TIME_LIMIT * placements / FULL_PLACEMENTS
    task = runner.EpisodeTask(f"HRISafety/Setup{setup}-v{version}", method, seed, seed,
                              env_kwargs={"layout": lay, "n_placements": placements,
                                          "max_episode_seconds": limit})
    row = runner.run_episode(task)
    return {"candidate": name, "method": method, "seed": seed, "status": row["status"],
            "time": float(row["completion_time_s"] or limit),
            "truncated": str(row["truncated"]) in ("True", "1", "true"),
            "placements": int(row["placements_done"] or 0),
            "contacts": int(row["contacts_robot_caused"] or 0)}


def asymmetry_margin(mean: dict[str, float], std: dict[str, float]) -> float:
    """Setup 7's margin (s): M-2's mean - std minus the larger of M-3's and M-4's mean + std;
    the asymmetry claim holds when it is positive."""
    return (mean["M-2"] - std["M-2"]) - max(mean[m] + std[m] for m in ("M-3", "M-4"))


EXPLAINED = {"M-2": ("M-2", {}), "M-3": ("M-3", {}), "M-4": ("M-4", {}),
             "M-2 on every pair": ("M-2", {"points": "all"}),
             "V_safe cap on every point": ("M-1", {"points": "all", "d_min": 0.0,
                                                   "d_max": 1e-6})}
"""What ``--explain`` runs: the compared methods, M-2 over every robot point x human segment
pair (as M-4 takes them), and the V_safe cap alone on every robot point (M-1 stopping below
1 um, i.e. at a contact only), each (method, keywords)."""


def restriction_tally(lay, method: str, seed: int = 0, **kwargs) -> tuple[float, float, float]:
    """Where ``method`` (with ``kwargs``) slows the robot in one full episode of setup 7 with
    layout ``lay`` (30 placements, scripted human, ``seed``): the completion time (s), the
    restriction integral (the integral of 1 - s over the episode, s: the applied scaler; s)
    and the share of it bound by a pair other than the closest one."""
    from hri_safety_gym.baselines.policies import TrajectoryPolicy
    from hri_safety_gym.methods import make_method

    env = make_method(method, gym.make(f"HRISafety/Setup7-v{LATEST['Setup7']}", layout=lay),
                      **kwargs)
    policy = TrajectoryPolicy(env)
    obs, info = env.reset(seed=seed)
    dt = float(env.unwrapped.control_dt)
    total = others = 0.0
    done = False
    while not done:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        diag = info.get("filter") or {}
        scale = diag.get("scale")
        if scale is not None and scale < 1.0:
            total += (1.0 - scale) * dt
            if not str(diag.get("binding_pair")).startswith("closest"):
                others += (1.0 - scale) * dt
    env.close()
    return float(info["time"]), total, others / total if total else 0.0


def explain(spec: str) -> str:
    """``--explain BEARING,ARM,X,Y``: :func:`restriction_tally` of :data:`EXPLAINED` on that
    setup 7 candidate (bearing deg, working arm, box shift m), seed 0, as text."""
    bearing, arm, x, y = spec.split(",")
    lay = replace(SETUPS[6], bearing=_D(float(bearing)), moving_arms=(arm,),
                  boxes_offset=(float(x), float(y)), reading=f"explained candidate {spec}")
    lines = []
    for label, (method, kwargs) in EXPLAINED.items():
        t, total, others = restriction_tally(lay, method, **kwargs)
        lines.append(f"{label}: {t:.1f} s, restriction integral {total:.2f} s, "
                     f"{others:.0%} of it bound by a pair other than the closest")
    return "\n".join(lines) + "\n"


def score(setup: int, runs: list[dict], ddof: int = 0) -> dict:
    """The per-setup claims over one candidate's episodes (see the module doc); ``ddof`` 1
    judges a full protocol's runs with the sample std, as :func:`full_protocol_claims`."""
    stats = {}
    for m in METHODS:
        t = np.array([r["time"] for r in runs if r["method"] == m])
        stats[m] = (float(t.mean()), float(t.std(ddof=ddof)) if len(t) > ddof else 0.0,
                    sum(r["truncated"] for r in runs if r["method"] == m))
    mean = {m: s[0] for m, s in stats.items()}
    std = {m: s[1] for m, s in stats.items()}
    claims = {"m1_slowest": mean["M-1"] >= max(mean[m] for m in METHODS[1:]) - 0.01,
              "m2_not_faster": mean["M-2"] >= mean["M-3"],
              "complete": all(stats[m][2] == 0 for m in METHODS[1:])}
    if setup in (1, 2, 6, 8):
        claims["m3_faster_m4"] = mean["M-3"] + std["M-3"] < mean["M-4"] - std["M-4"]
    if setup == 7:
        claims["asymmetry"] = asymmetry_margin(mean, std) > 0.0
    out = {f"{m}_s": f"{stats[m][0]:.1f} +- {stats[m][1]:.1f}" + (
        f" ({stats[m][2]} cut)" if stats[m][2] else "") for m in METHODS}
    out.update({k: "holds" if v else "no" for k, v in claims.items()})
    out["claims_holding"] = sum(claims.values())
    out["claims_total"] = len(claims)
    out["m1_cut"] = stats["M-1"][2]
    out["robot_caused_contacts"] = sum(r["contacts"] for r in runs)
    if setup == 7:
        out["asym_margin_s"] = f"{asymmetry_margin(mean, std):+.1f}"
    return out


FULL_FIELDS = ("M-1_s", "M-2_s", "M-3_s", "M-4_s", "m1_slowest", "m2_not_faster", "asymmetry",
               "complete", "claims_holding", "asym_margin_s", "robot_caused_contacts")
"""The full protocol's figures of a candidate, stored under ``full_`` + name."""


def full_protocol_stage(setup: int, rows: list[dict], n: int, episodes: int = 10) -> None:
    """Run the full protocol (30 placements, 400 s, seeds 0..episodes-1, M-1..M-4, scripted
    human, the latest id) for the ``n`` scored candidates of ``rows`` with the most claims,
    then the largest asymmetry margin, and store its figures in their rows (``full_*``)."""
    version = LATEST[f"Setup{setup}"]
    scored = [r for r in rows if r.get("claims_total")]
    scored.sort(key=lambda r: (-int(r["claims_holding"]),
                               -float(r.get("asym_margin_s") or 0.0)))
    for r in scored[:n]:
        runs = [_episode((setup, r["candidate"], r["_layout"], m, seed, FULL_PLACEMENTS,
                          version)) for m in METHODS for seed in range(episodes)]
        full = score(setup, runs, ddof=1)
        r.update({f"full_{k}": full.get(k, "") for k in FULL_FIELDS})
        print(f"  full protocol {r['candidate']}: " + ", ".join(
            f"{m} {full[f'{m}_s']}" for m in METHODS)
            + f", margin {full.get('asym_margin_s', '')} s", flush=True)


def withdrawal_screen(rows: list[dict], cap: float, version: int) -> None:
    """Stage 2 of the setup 3 pass on ``rows`` (in place): M-4+Withdrawal, 30 placements,
    seeds :data:`SCREEN_SEEDS`, each episode cut at ``cap`` s, up to and with the first episode
    that does not complete (``wd_completed``, ``wd_times_s``, ``wd_mean_s``)."""
    for r in rows:
        start = time.perf_counter()
        times: list[float | None] = []
        for seed in SCREEN_SEEDS:
            run = _episode((3, r["candidate"], r["_layout"], WITHDRAWAL, seed, FULL_PLACEMENTS,
                            version, cap))
            done = (run["status"] == "ok" and not run["truncated"]
                    and run["placements"] == FULL_PLACEMENTS)
            times.append(run["time"] if done else None)
            if not done:
                break
        done_times = [t for t in times if t is not None]
        r.update(wd_completed=len(done_times),
                 wd_times_s=" ".join("cut" if t is None else f"{t:.1f}" for t in times),
                 wd_mean_s=f"{np.mean(done_times):.1f}" if done_times else "")
        print(f"  screen {r['candidate']} (exposure {r.get('exposure', '')}): "
              f"{r['wd_times_s']} ({time.perf_counter() - start:.0f} s)", flush=True)


def reference_rows(results_csv: str, env: str = "Setup3-v3") -> dict[str, tuple[float, float]]:
    """Mean and sample std (s) of the completion time per method of ``env``'s rows in a full
    protocol's ``results.csv`` (the shipped layout's, to compare a candidate with)."""
    with open(results_csv, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["env"] == env and r["status"] == "ok"]
    out = {}
    for m in sorted({r["method"] for r in rows}):
        t = np.array([float(r["completion_time_s"]) for r in rows if r["method"] == m])
        out[m] = (float(t.mean()), float(t.std(ddof=1)) if len(t) > 1 else 0.0)
    return out


def setup3_full_protocol(rows: list[dict], n: int, reference: str | None, version: int,
                         episodes: int = 10) -> None:
    """Stage 3 of the setup 3 pass: the full protocol (30 placements, 400 s, seeds
    0..episodes-1, :data:`SETUP3_METHODS`, scripted human) for the ``n`` screened candidates
    with the most claims, then the most interaction, each judged by the criterion of the
    module doc against ``reference``, a ``results.csv`` (None: :data:`SETUP3_FIRST_ROWS`;
    ``qualifies``, ``full_*``)."""
    ref = SETUP3_FIRST_ROWS if reference is None else reference_rows(reference)
    scored = [r for r in rows if r.get("claims_total")]
    scored.sort(key=lambda r: (-int(r["claims_holding"]), -float(r["near_share"])))
    for r in scored[:n]:
        start = time.perf_counter()
        runs = [_episode((3, r["candidate"], r["_layout"], m, seed, FULL_PLACEMENTS, version))
                for m in SETUP3_METHODS for seed in range(episodes)]
        mean, std, cut = {}, {}, {}
        for m in SETUP3_METHODS:
            mine = [x for x in runs if x["method"] == m]
            t = np.array([x["time"] for x in mine])
            mean[m], std[m] = float(t.mean()), float(t.std(ddof=1))
            cut[m] = sum(x["truncated"] or x["status"] != "ok" for x in mine)
            r[f"full_{m}_s"] = f"{mean[m]:.1f} +- {std[m]:.1f}" + (
                f" ({cut[m]} cut)" if cut[m] else "")
        contacts = sum(x["contacts"] for x in runs)
        worse = [f"{m} {mean[m]:.1f} > {ref[m][0]:.1f} + {ref[m][1]:.1f}"
                 for m in SETUP3_SPREAD_ROWS if mean[m] > ref[m][0] + ref[m][1]]
        checks = {"withdrawal completes": cut[WITHDRAWAL] == 0,
                  "M-1 slowest": mean["M-1"] >= max(mean[m] for m in METHODS[1:]) - 0.01,
                  "M-2 not faster than M-3": mean["M-2"] >= mean["M-3"],
                  "M-2..M-4, GVM-SI complete": all(cut[m] == 0 for m in SETUP3_SPREAD_ROWS),
                  "no robot-caused contact": contacts == 0,
                  "no row worse than its spread": not worse}
        failed = [k for k, v in checks.items() if not v]
        r.update(full_robot_caused_contacts=contacts, full_worse_rows="; ".join(worse),
                 qualifies="yes" if not failed else "no: " + ", ".join(failed))
        print(f"  full protocol {r['candidate']}: " + ", ".join(
            f"{m} {r[f'full_{m}_s']}" for m in SETUP3_METHODS)
            + f"; {r['qualifies']} ({time.perf_counter() - start:.0f} s)", flush=True)


def row_layout(r: dict):
    """The layout of a setup 3 pass's row of the CSV table (bearing, arm, box shift, idle
    pose), as its stage 1 built it."""
    arm = r["arm"]
    pose = idle_poses("left" if arm == "right" else "right")[r["idle"]]
    x, y = (float(v) for v in r["offset"].strip("()").split(","))
    return replace(SETUPS_V2[2], bearing=_D(float(r["bearing_deg"])), moving_arms=(arm,),
                   boxes_offset=(x, y), idle_pose=pose,
                   reading=f"search candidate {r['candidate']}")


def setup3_more_full(path: Path, n: int, reference: str | None) -> list[dict]:
    """``--setup3 --more-full N``: the full protocol for the next ``n`` screened candidates of
    the table at ``path`` not yet run on it (in the order of stage 3), re-selected; the
    table is rewritten in place and returned."""
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        fields, table = list(reader.fieldnames or ()), list(reader)
    todo = [r for r in table if r.get("claims_total") and not r.get("qualifies")]
    for r in todo:
        r["_layout"] = row_layout(r)
    setup3_full_protocol(todo, n, reference, LATEST["Setup3"])
    select_setup3(table)
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(table)
    return table


def select_setup3(table: list[dict]) -> dict | None:
    """The chosen candidate of the setup 3 pass (marked in place), or None: among those that
    qualify on the full protocol (module doc), the most interaction, then the smallest change
    of bearing, then of box shift, from the shipped layout (the first pass's)."""
    shipped = SETUPS_V2[2]

    def change(r: dict) -> tuple:
        bearing = abs(float(r["bearing_deg"]) - math.degrees(shipped.bearing))
        x, y = (float(v) for v in r["offset"].strip("()").split(","))
        return (-float(r["near_share"]), bearing,
                math.hypot(x - shipped.boxes_offset[0], y - shipped.boxes_offset[1]))

    for r in table:
        r["chosen"] = ""
    qualifying = [r for r in table if r.get("qualifies") == "yes"]
    best = min(qualifying, key=change) if qualifying else None
    for r in table:  # the outcome of every valid candidate, in its reason
        if r is best:
            r["chosen"] = r["reason"] = "chosen"
        elif r.get("static") != "valid":
            continue
        elif r.get("qualifies") == "yes":
            r["reason"] = "qualifies; less interaction or farther from the shipped layout"
        elif r.get("qualifies"):
            r["reason"] = f"does not qualify ({r['qualifies'].removeprefix('no: ')})"
        elif r.get("claims_total"):
            r["reason"] = "screened 10/10; not run on the full protocol"
        elif r.get("wd_times_s"):
            r["reason"] = (f"M-4+Withdrawal cut in seed {len(r['wd_times_s'].split()) - 1} "
                           "of the screen")
        else:
            r["reason"] = "valid; not screened (less interaction than the screened ones)"
    return best


def select(table: list[dict]) -> dict[int, dict]:
    """Mark the chosen candidate of every setup in ``table`` (in place) and return them.

    Per setup, among the scored candidates: the most per-setup claims holding. Then the claim
    over all setups, "M-1 is cut at 400 s in some robot configurations" (not in all): while M-1
    is cut in every chosen setup, the first setup (in order) with an equally good candidate in
    which M-1 finishes takes it. Remaining ties: the most interaction (``near_share``), then the
    smallest change of bearing from v1.
    """
    def better(r: dict, setup: int) -> tuple:
        v1 = math.degrees(SETUPS[setup - 1].bearing)
        bearing = float(r["bearing_deg"])
        change = abs((bearing - v1 + 180.0) % 360.0 - 180.0)
        return (int(r["claims_holding"]), float(r["near_share"]), -change)

    for r in table:
        r["chosen"] = ""
    scored: dict[int, list[dict]] = {}
    for r in table:
        if r.get("claims_total") not in (None, ""):
            scored.setdefault(int(r["setup"]), []).append(r)
    chosen = {setup: max(rows, key=lambda r, s=setup: better(r, s))
              for setup, rows in scored.items()}
    if all(int(r["m1_cut"]) > 0 for r in chosen.values()):
        for setup in sorted(chosen):
            finishing = [r for r in scored[setup] if int(r["m1_cut"]) == 0
                         and int(r["claims_holding"]) == int(chosen[setup]["claims_holding"])]
            if finishing:
                chosen[setup] = max(finishing, key=lambda r, s=setup: better(r, s))
                break
    for r in chosen.values():
        r["chosen"] = "chosen"
    return chosen


def markdown_summary(table: list[dict]) -> str:
    """Per setup: candidates, how many each check rejected, and every scored candidate with its
    outcome (the chosen one in bold)."""
    lines = ["| setup | pass | candidates | box near a target | human cannot do the task | home | "
             "idle | reach | valid | scored |", "|---|---|---|---|---|---|---|---|---|---|"]
    groups = sorted({(int(r["setup"]), r.get("pass", "first")) for r in table},
                    key=lambda g: (g[0], g[1] != "first"))
    for setup, pas in groups:
        rows = [r for r in table if int(r["setup"]) == setup and r.get("pass", "first") == pas]
        count = {k: 0 for k in ("box", "human", "home", "idle", "reach")}
        for r in rows:
            reason = r["reason"]
            if reason.startswith("a box"):
                count["box"] += 1
            elif reason.startswith(("the human", "invalid")):
                count["human"] += 1
            elif r["static"] == "invalid":
                count[reason.split(":")[0]] += 1
        valid = sum(r["static"] == "valid" for r in rows)
        scored = sum(bool(r.get("claims_total")) for r in rows)
        lines.append(f"| {setup} | {pas} | {len(rows)} | {count['box']} | {count['human']} | "
                     f"{count['home']} | {count['idle']} | {count['reach']} | {valid} | "
                     f"{scored} |")
    lines += ["", "Scored candidates (short episodes; times in s, mean +- std over the seeds):",
              "", "| candidate | home (m) | near share | M-1 | M-2 | M-3 | M-4 | claims | "
              "chosen |", "|---|---|---|---|---|---|---|---|---|"]
    for r in table:
        if not r.get("claims_total"):
            continue
        missed = [k for k in ("m1_slowest", "m2_not_faster", "m3_faster_m4", "asymmetry",
                              "complete") if r.get(k) == "no"]
        name = f"**{r['candidate']}**" if r.get("chosen") else r["candidate"]
        lines.append(f"| {name} | {r['home_m']} | {r['near_share']} | {r['M-1_s']} | "
                     f"{r['M-2_s']} | {r['M-3_s']} | {r['M-4_s']} | "
                     f"{r['claims_holding']}/{r['claims_total']}"
                     + (f" (not: {', '.join(missed)})" if missed else "") + " | "
                     + ("chosen" if r.get("chosen") else "") + " |")
    return "\n".join(lines) + "\n"


def full_protocol_claims(results_csv: str) -> str:
    """The claims of section 3.4.1 over a full-protocol ``results.csv`` (10 episodes), as
    markdown: each marked holds / does not hold with its numbers."""
    with open(results_csv, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"
                and r["env"].startswith("Setup")]
    stats: dict[tuple[int, str], tuple[float, float, int, int]] = {}
    for r in rows:
        key = (int(r["env"].split("-")[0].removeprefix("Setup")), r["method"])
        stats.setdefault(key, (0.0, 0.0, 0, 0))
    for key in list(stats):
        runs = [r for r in rows if r["env"].startswith(f"Setup{key[0]}-")
                and r["method"] == key[1]]
        t = np.array([float(r["completion_time_s"]) for r in runs])
        cut = sum(r["truncated"] in ("True", "1", "true") for r in runs)
        stats[key] = (float(t.mean()), float(t.std(ddof=1)) if len(t) > 1 else 0.0, cut,
                      len(runs))
    setups = sorted({k[0] for k in stats})
    methods = sorted({k[1] for k in stats})

    def ms(s: int, m: str) -> str:
        mean, std, cut, n = stats[(s, m)]
        return f"{mean:.1f} ± {std:.1f}" + (f" ({cut}/{n} cut)" if cut else "")

    lines = []
    fig_3_25 = [m for m in ("M-2", "M-3", "M-4") if m in methods]  # the compared methods
    slowest = {s: all(stats[(s, "M-1")][0] >= stats[(s, m)][0] - 0.01 for m in fig_3_25)
               for s in setups}
    cut = {s: stats[(s, "M-1")][2] > 0 for s in setups}
    ok = all(slowest.values()) and any(cut.values()) and not all(cut.values())
    lines.append(f"- M-1 is the slowest method (of M-1..M-4, Fig. 3.25) in every setup and cut at "
                 f"400 s in some but not all: **{'holds' if ok else 'does not hold'}** (slowest in "
                 f"{sum(slowest.values())}/{len(setups)} setups; cut in setups "
                 f"{[s for s in setups if cut[s]]}: " + "; ".join(
                     f"{s}: {ms(s, 'M-1')}" for s in setups) + ")")
    m2 = {s: stats[(s, "M-2")][0] >= stats[(s, "M-3")][0] for s in setups}
    verdict = "holds" if all(m2.values()) else "does not hold"
    pairs = "; ".join(f"{s}: M-2 {ms(s, 'M-2')} vs M-3 {ms(s, 'M-3')}" for s in setups)
    lines.append(f"- M-2 is never faster than M-3: **{verdict}** ({pairs})")
    sig = {}
    for s in (1, 2, 6, 8):
        if s in setups:
            a, b = stats[(s, "M-3")], stats[(s, "M-4")]
            sig[s] = a[0] + a[1] < b[0] - b[1]
    lines.append(f"- M-3 significantly faster than M-4 (non-overlapping mean ± std) in setups 1, "
                 f"2, 6, 8: **{'holds' if sig and all(sig.values()) else 'does not hold'}** ("
                 + "; ".join(f"{s}: M-3 {ms(s, 'M-3')} vs M-4 {ms(s, 'M-4')} "
                             f"{'significant' if v else 'not significant'}"
                             for s, v in sig.items()) + ")")
    if 7 in setups:
        two = stats[(7, "M-2")]
        asym = all(stats[(7, m)][0] + stats[(7, m)][1] < two[0] - two[1] for m in ("M-3", "M-4"))
        lines.append(f"- Setup 7 shows the asymmetry, M-3 and M-4 clearly faster than M-2: "
                     f"**{'holds' if asym else 'does not hold'}** (M-2 {ms(7, 'M-2')}, M-3 "
                     f"{ms(7, 'M-3')}, M-4 {ms(7, 'M-4')})")
    late = [(s, m) for s in setups for m in methods if m != "M-1" and stats[(s, m)][2]]
    lines.append(f"- Every method other than M-1 completes every setup within 400 s: "
                 f"**{'holds' if not late else 'does not hold'}**"
                 + (" (cut: " + "; ".join(f"{m} in setup {s}: {ms(s, m)}" for s, m in late)
                    + ")" if late else ""))
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--setups", default="1-8")
    parser.add_argument("--per-setup", type=int, default=4)
    parser.add_argument("--seeds", default="0,1")
    parser.add_argument("--placements", type=int, default=10)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", default="docs/layout_search.csv")
    parser.add_argument("--wide", action="store_true",
                        help="the second pass: wider bearing windows and box shifts")
    parser.add_argument("--setup7", nargs="?", const="coarse", choices=("coarse", "fine"),
                        help="the setup 7 pass: every back-to-back bearing, box arcs beside and "
                             "behind the body, on the latest id (see the module doc); 'fine': "
                             "its finer grid around the coarse pass's best")
    parser.add_argument("--setup3", action="store_true",
                        help="the setup 3 pass: the wide grid on the latest id, screened with "
                             "M-4+Withdrawal (see the module doc)")
    parser.add_argument("--screen-cap", type=float, default=150.0,
                        help="the setup 3 pass's screen: episode time limit (s)")
    parser.add_argument("--more-full", type=int, default=None, metavar="N",
                        help="the setup 3 pass: only run the full protocol for the next N "
                             "screened candidates of the --out table (0: none), and "
                             "re-select")
    parser.add_argument("--reference", default=None,
                        help="the setup 3 pass: a results.csv of the layout to compare with "
                             "(default: the first layout's rows, SETUP3_FIRST_ROWS)")
    parser.add_argument("--full-protocol", type=int, default=0, metavar="N",
                        help="run the full protocol for the N best scored candidates per setup")
    parser.add_argument("--summary", default=None,
                        help="only re-select on an existing --out table (several runs merged) "
                             "and write its markdown summary here")
    parser.add_argument("--claims", default=None, metavar="RESULTS_CSV",
                        help="only mark the claims on a full protocol's results.csv")
    parser.add_argument("--append", action="store_true",
                        help="append the rows to an existing --out table of the same columns")
    parser.add_argument("--explain", default=None, metavar="BEARING,ARM,X,Y",
                        help="only tally where M-2, M-3 and M-4 slow the robot in a setup 7 "
                             "candidate (seed 0 of the full protocol)")
    args = parser.parse_args()
    if args.explain:
        print(explain(args.explain), end="")
        return 0
    if args.claims:
        print(full_protocol_claims(args.claims), end="")
        return 0
    if args.setup3 and args.more_full is not None:
        best = select_setup3(setup3_more_full(Path(args.out), args.more_full, args.reference))
        print("setup 3: " + ("no candidate qualifies" if best is None
                             else f"chosen {best['candidate']}"), flush=True)
        return 0
    if args.summary:
        with open(args.out, newline="") as f:
            reader = csv.DictReader(f)
            fields, table = reader.fieldnames, list(reader)
        for setup, best in sorted(select(table).items()):
            print(f"setup {setup}: chosen {best['candidate']}")
        with open(args.out, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=fields)
            writer.writeheader()
            writer.writerows(table)
        Path(args.summary).write_text(markdown_summary(table))
        print(f"re-selected in {args.out}, wrote {args.summary}")
        return 0
    lo, _, hi = args.setups.partition("-")
    setups = range(int(lo), int(hi or lo) + 1)
    seeds = [int(s) for s in args.seeds.split(",")]
    start = time.perf_counter()
    table: list[dict] = []
    pass_name = ({"coarse": "setup7", "fine": "setup7-fine"}[args.setup7] if args.setup7
                 else "setup3" if args.setup3 else "wide" if args.wide else "first")
    if args.setup7:
        setups = range(7, 8)
    if args.setup3:
        setups = range(3, 4)
    version = (LATEST["Setup7"] if args.setup7 else LATEST["Setup3"] if args.setup3 else 1)
    for setup in setups:
        rows = static_stage(setup, pass_name)
        for r in rows:
            r["pass"] = pass_name
        valid = [r for r in rows if r["static"] == "valid"]
        print(f"setup {setup}: {len(rows)} candidates, {len(valid)} valid "
              f"({time.perf_counter() - start:.0f} s)", flush=True)
        v1_bearing = math.degrees(SETUPS[setup - 1].bearing)
        valid.sort(key=lambda r: (-float(r["near_share"]),
                                  abs(float(r["bearing_deg"]) - v1_bearing)))
        chosen_rows = valid[:args.per_setup]
        if args.setup3:
            withdrawal_screen(chosen_rows, args.screen_cap, version)
            chosen_rows = [r for r in chosen_rows if r["wd_completed"] == len(SCREEN_SEEDS)]
        jobs = [(setup, r["candidate"], r["_layout"], m, s, args.placements, version)
                for r in chosen_rows for m in METHODS for s in seeds]
        if args.workers > 1:
            with ProcessPoolExecutor(args.workers) as pool:
                runs = list(pool.map(_episode, jobs))
        else:
            runs = [_episode(j) for j in jobs]
        for r in chosen_rows:
            r.update(score(setup, [x for x in runs if x["candidate"] == r["candidate"]]))
        if args.full_protocol and args.setup3:
            setup3_full_protocol(rows, args.full_protocol, args.reference, version)
        elif args.full_protocol:
            full_protocol_stage(setup, rows, args.full_protocol)
        table += rows
    if args.setup7:  # nothing is chosen here: the full protocol judges (docs/layouts.md)
        scored = sorted((r for r in table if r.get("claims_total")),
                        key=lambda r: -float(r["asym_margin_s"]))
        for r in scored[:5]:
            print(f"setup 7: {r['candidate']}, margin {r['asym_margin_s']} s, " + ", ".join(
                f"{m} {r[f'{m}_s']}" for m in METHODS), flush=True)
    elif args.setup3:  # the criterion of the module doc, on the full protocol
        best = select_setup3(table)
        print("setup 3: " + ("no candidate qualifies" if best is None else
                             f"chosen {best['candidate']}, " + ", ".join(
                                 f"{m} {best[f'full_{m}_s']}" for m in SETUP3_METHODS)),
              flush=True)
    else:
        for setup, best in sorted(select(table).items()):
            print(f"setup {setup}: chosen {best['candidate']}, {best['claims_holding']}/"
                  f"{best['claims_total']} claims, " + ", ".join(
                      f"{m} {best[f'{m}_s']}" for m in METHODS), flush=True)
    fields = ["pass", "setup", "candidate", "bearing_deg", "arm", "offset", "idle", "static",
              "home_m", "idle_m", "reach_m", "near_share", *(f"{m}_s" for m in METHODS),
              "m1_slowest", "m2_not_faster", "m3_faster_m4", "asymmetry", "complete",
              "claims_holding", "claims_total", "m1_cut", "robot_caused_contacts", "chosen",
              "reason"]
    if args.setup7:
        fields[-2:-2] = ["asym_margin_s", *(f"full_{k}" for k in FULL_FIELDS)]
    if args.setup3:
        fields.remove("m3_faster_m4")
        fields.remove("asymmetry")
        fields[-2:-2] = ["exposure", "exposed_target", "wd_completed", "wd_times_s",
                         "wd_mean_s", *(f"full_{m}_s" for m in SETUP3_METHODS),
                         "full_robot_caused_contacts", "full_worse_rows", "qualifies"]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    append = args.append and out.exists()
    with out.open("a" if append else "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        if not append:
            writer.writeheader()
        writer.writerows(table)
    print(f"wrote {out} ({len(table)} candidates) in {time.perf_counter() - start:.0f} s "
          f"with seeds {seeds}, {args.placements} placements, {args.workers} worker(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
