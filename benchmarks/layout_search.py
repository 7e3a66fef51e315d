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
from hri_safety_gym.envs.layouts import MIN_BOX_TARGET_CLEARANCE, SETUPS
from hri_safety_gym.envs.validity import check_setup
from hri_safety_gym.errors import HRISafetyError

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


def idle_poses(idle_side: str) -> dict[str, tuple[tuple[str, float], ...]]:
    """The idle arm's rest poses searched (rad over the rest pose), in the order tried."""
    return {"plumb": (),
            "abducted": ((f"{idle_side}_shoulder_abduction", 0.35),),
            "folded": ((f"{idle_side}_shoulder_flexion", 0.2),
                       (f"{idle_side}_elbow_flexion", 2.0))}


def _row(setup: int, name: str, bearing: int, arm: str, offset, idle: str) -> dict:
    return {"setup": setup, "candidate": name, "bearing_deg": bearing, "arm": arm,
            "offset": f"({offset[0]:+.2f}, {offset[1]:+.2f})", "idle": idle, "static": "",
            "home_m": "", "idle_m": "", "reach_m": "", "near_share": "", "reason": ""}


def static_stage(setup: int, wide: bool = False) -> list[dict]:
    """Stage 1 rows of one setup: every (bearing, arm, offset) with the idle arm plumb; the
    other idle poses are tried, in order, only where the idle arm is what fails."""
    v1 = SETUPS[setup - 1]
    env = gym.make(f"HRISafety/Setup{setup}-v1")
    env.reset(seed=0)
    base = env.unwrapped
    lo, hi, step = (WIDE_WINDOWS.get(setup, WINDOWS[setup]) if wide else WINDOWS[setup])
    offsets = WIDE_OFFSETS if wide else OFFSETS
    rows = []
    for bearing in range(lo, hi + 1, step):
        for arm in ("right", "left"):
            idle_side = "left" if arm == "right" else "right"
            idle_segments = tuple(f"{idle_side.capitalize()}{s}"
                                  for s in ("UpperArm", "ForeArm", "Hand"))
            for k, offset in enumerate(offsets):
                for idle, pose in idle_poses(idle_side).items():
                    name = (f"S{setup}-b{bearing:+d}-{arm[0]}-{'w' if wide else 'o'}{k}-"
                            f"{idle}")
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
                    if not failed or not any(seg in c.detail for c in failed
                                             for seg in idle_segments):
                        break  # valid, or failing for another reason than the idle arm
    env.close()
    return rows


def _episode(args: tuple) -> dict:
    from hri_safety_gym.evaluation import runner

    setup, name, lay, method, seed, placements = args
    limit = FULL_TIME_LIMIT * placements / FULL_PLACEMENTS
    task = runner.EpisodeTask(f"HRISafety/Setup{setup}-v1", method, seed, seed,
                              env_kwargs={"layout": lay, "n_placements": placements,
                                          "max_episode_seconds": limit})
    row = runner.run_episode(task)
    return {"candidate": name, "method": method, "seed": seed, "status": row["status"],
            "time": float(row["completion_time_s"] or limit),
            "truncated": str(row["truncated"]) in ("True", "1", "true"),
            "contacts": int(row["contacts_robot_caused"] or 0)}


def score(setup: int, runs: list[dict]) -> dict:
    """The per-setup claims over one candidate's episodes (see the module doc)."""
    stats = {}
    for m in METHODS:
        t = np.array([r["time"] for r in runs if r["method"] == m])
        stats[m] = (float(t.mean()), float(t.std()),
                    sum(r["truncated"] for r in runs if r["method"] == m))
    mean = {m: s[0] for m, s in stats.items()}
    std = {m: s[1] for m, s in stats.items()}
    claims = {"m1_slowest": mean["M-1"] >= max(mean[m] for m in METHODS[1:]) - 0.01,
              "m2_not_faster": mean["M-2"] >= mean["M-3"],
              "complete": all(stats[m][2] == 0 for m in METHODS[1:])}
    if setup in (1, 2, 6, 8):
        claims["m3_faster_m4"] = mean["M-3"] + std["M-3"] < mean["M-4"] - std["M-4"]
    if setup == 7:
        claims["asymmetry"] = all(mean[m] + std[m] < mean["M-2"] - std["M-2"]
                                  for m in ("M-3", "M-4"))
    out = {f"{m}_s": f"{stats[m][0]:.1f} +- {stats[m][1]:.1f}" + (
        f" ({stats[m][2]} cut)" if stats[m][2] else "") for m in METHODS}
    out.update({k: "holds" if v else "no" for k, v in claims.items()})
    out["claims_holding"] = sum(claims.values())
    out["claims_total"] = len(claims)
    out["m1_cut"] = stats["M-1"][2]
    out["robot_caused_contacts"] = sum(r["contacts"] for r in runs)
    return out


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
    parser.add_argument("--summary", default=None,
                        help="only re-select on an existing --out table (several runs merged) "
                             "and write its markdown summary here")
    parser.add_argument("--claims", default=None, metavar="RESULTS_CSV",
                        help="only mark the claims on a full protocol's results.csv")
    args = parser.parse_args()
    if args.claims:
        print(full_protocol_claims(args.claims), end="")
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
    for setup in setups:
        rows = static_stage(setup, args.wide)
        for r in rows:
            r["pass"] = "wide" if args.wide else "first"
        valid = [r for r in rows if r["static"] == "valid"]
        print(f"setup {setup}: {len(rows)} candidates, {len(valid)} valid "
              f"({time.perf_counter() - start:.0f} s)", flush=True)
        v1_bearing = math.degrees(SETUPS[setup - 1].bearing)
        valid.sort(key=lambda r: (-float(r["near_share"]),
                                  abs(float(r["bearing_deg"]) - v1_bearing)))
        chosen_rows = valid[:args.per_setup]
        jobs = [(setup, r["candidate"], r["_layout"], m, s, args.placements)
                for r in chosen_rows for m in METHODS for s in seeds]
        if args.workers > 1:
            with ProcessPoolExecutor(args.workers) as pool:
                runs = list(pool.map(_episode, jobs))
        else:
            runs = [_episode(j) for j in jobs]
        for r in chosen_rows:
            r.update(score(setup, [x for x in runs if x["candidate"] == r["candidate"]]))
        table += rows
    for setup, best in sorted(select(table).items()):
        print(f"setup {setup}: chosen {best['candidate']}, {best['claims_holding']}/"
              f"{best['claims_total']} claims, " + ", ".join(
                  f"{m} {best[f'{m}_s']}" for m in METHODS), flush=True)
    fields = ["pass", "setup", "candidate", "bearing_deg", "arm", "offset", "idle", "static",
              "home_m", "idle_m", "reach_m", "near_share", *(f"{m}_s" for m in METHODS),
              "m1_slowest", "m2_not_faster", "m3_faster_m4", "asymmetry", "complete",
              "claims_holding", "claims_total", "m1_cut", "robot_caused_contacts", "chosen",
              "reason"]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(table)
    print(f"wrote {out} ({len(table)} candidates) in {time.perf_counter() - start:.0f} s "
          f"with seeds {seeds}, {args.placements} placements, {args.workers} worker(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
