"""The files of falsification, and the saved motions read back.

For searches (:class:`~hri_safety_gym.evaluation.falsify.searches.SearchResult`):
``motions/<env>__<method>__worst<k>.csv`` (+ ``.json``: what the file is, its robustness, how
to replay it) for the worst motions, each replayed once more to check it (:func:`save_worst`);
``history.csv``, every evaluation (:func:`write_history`); ``figures/convergence.png|svg``,
the best robustness against evaluations (:func:`plot_convergence`); the report's table
(:func:`summary_line`, :func:`falsify_markdown`).

Read back: :func:`saved_motions` finds the sidecars of a folder and
:func:`motion_replay_tasks` makes each a
:class:`~hri_safety_gym.evaluation.falsify.objective.ReplayTask` again
(``hri-safety-gym smoke --motions DIR`` replays saved motions as regression tests).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation.backends import Backend
from hri_safety_gym.evaluation.falsify.objective import ReplayTask, replay
from hri_safety_gym.evaluation.falsify.searches import N_WORST, SearchResult
from hri_safety_gym.evaluation.falsify.space import MotionFactory

HISTORY_FIELDS = ("env", "method", "evaluation", "generation", "robustness", "valid",
                  "robot_caused_contacts", "iso_transient_exceeded", "min_distance_m",
                  "approach_clearance_m", "violation")
"""Columns of ``history.csv`` (one row per evaluation; no wall times, so that a search with the
same seed writes the same file)."""


def motion_stem(result: SearchResult, rank: int) -> str:
    """File stem of the ``rank``-th worst motion (1 = worst) of a search."""
    return f"{result.env}__{result.method}__worst{rank}"


def save_worst(result: SearchResult, directory: Path, n: int = N_WORST,
               pool: Backend | None = None) -> list[dict[str, Any]]:
    """Write the ``n`` worst simulated motions of ``result`` as CSV motion files with a JSON
    sidecar each, replay every file once more (``pool``) and record whether it reproduced its
    robustness exactly; returns the sidecars' contents."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    factory = MotionFactory(result.space, result.seed)
    entries, tasks = [], []
    for rank, c in enumerate(result.worst(n), start=1):
        stem = motion_stem(result, rank)
        motion = factory.motion(c.x)
        path = factory.write(motion, directory / f"{stem}.csv")
        speed, acceleration = motion.hand_speeds(result.space.rate)
        p = motion.perturbation
        entries.append({
            "motion_file": path.name, "env": result.env_id, "method": result.method,
            "method_kwargs": result.method_kwargs, "seed": result.seed,
            "seconds": result.space.seconds, "rank": rank, "evaluation": c.evaluation,
            "robustness": c.robustness,
            "robot_caused_contacts": int(c.result.get("robot_caused_contacts", 0)),
            "iso_transient_exceeded": int(c.result.get("iso_transient_exceeded", 0)),
            "min_distance_m": c.result.get("min_distance_m"), "arm": result.arm,
            "peak_hand_speed_mps": speed, "peak_hand_acceleration_mps2": acceleration,
            "perturbation": {"knot_times_s": p.knot_times.tolist(),
                             "offsets_m": p.offsets.tolist(), "rates": p.rates.tolist()},
            "vector": [float(v) for v in c.x], "optimizer": result.optimizer,
            "replay": f"gym.make({result.env_id!r}, human='replay', motion_file=..., "
                      f"max_episode_seconds={result.space.seconds:g}), method "
                      f"{result.method} {result.method_kwargs or ''}, seed {result.seed}"})
        tasks.append(ReplayTask(result.env_id, result.method,
                                tuple(result.method_kwargs.items()), result.seed,
                                result.space.seconds, motion_file=str(path), index=rank))
    replays = (pool or Backend(1)).map(replay, tasks)
    for entry, again in zip(entries, replays, strict=True):
        entry["replayed_robustness"] = again["robustness"]
        entry["reproduced"] = bool(again["robustness"] == entry["robustness"])
        sidecar = directory / f"{Path(entry['motion_file']).stem}.json"
        sidecar.write_text(json.dumps(entry, indent=2, sort_keys=True) + "\n")
    return entries


def write_history(results: Sequence[SearchResult], path: Path) -> Path:
    """``history.csv``: one row per evaluation of every search (:data:`HISTORY_FIELDS`)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=HISTORY_FIELDS)
        writer.writeheader()
        for r in results:
            for c in r.candidates:
                writer.writerow({
                    "env": r.env, "method": r.method, "evaluation": c.evaluation,
                    "generation": c.generation, "robustness": repr(float(c.robustness)),
                    "valid": int(c.valid),
                    "robot_caused_contacts": c.result.get("robot_caused_contacts", ""),
                    "iso_transient_exceeded": c.result.get("iso_transient_exceeded", ""),
                    "min_distance_m": _fmt(c.result.get("min_distance_m")),
                    "approach_clearance_m": _fmt(c.result.get("approach_clearance_m")),
                    "violation": repr(float(c.violation))})
    return path


def _fmt(value: Any) -> str:
    return "" if value is None else repr(float(value))


def plot_convergence(results: Sequence[SearchResult], fig_dir: Path) -> list[Path]:
    """``convergence.png|svg``: the best robustness found against evaluations, one panel per
    env, one line per method (symlog axis: failures below 0)."""
    from matplotlib.figure import Figure

    from hri_safety_gym.evaluation.plots import _save, method_style, ordered_methods

    envs = list(dict.fromkeys(r.env for r in results))
    fig = Figure(figsize=(4.2 * len(envs), 3.4), layout="constrained")
    axes = fig.subplots(1, len(envs), squeeze=False)[0]
    for ax, env in zip(axes, envs, strict=True):
        mine = [r for r in results if r.env == env]
        methods = ordered_methods(r.method for r in mine)
        for rank, method in enumerate(methods):
            for r in (r for r in mine if r.method == method):
                best = r.best_so_far()
                best = np.where(np.isfinite(best), best, np.nan)
                label = method + (f" ({r.optimizer})" if r.optimizer != "cma" else "")
                ax.step(np.arange(1, len(best) + 1), best, where="post", label=label,
                        **method_style(method, rank, len(methods)))
        ax.axhline(0.0, color="k", lw=0.8)
        ax.axhline(-1.0, color="k", lw=0.6, ls=":")
        ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_title(env)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("best robustness (m; < 0: -energy ratio)")
        ax.legend(fontsize=7)
    return _save(fig, Path(fig_dir), "convergence")


REPORT_COLUMNS = ("env", "method", "optimizer", "budget", "simulated", "rejected (limits)",
                  "best robustness", "robot-caused contact found", "first at evaluation",
                  "ISO transient exceeded",
                  "worst motion", "replays exactly", "wall time (s)")
"""Columns of ``falsify.md``'s table."""


def summary_line(result: SearchResult, saved: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One line of the report's table (plain data)."""
    simulated = sum(c.valid for c in result.candidates)
    best = result.best
    return {"env": result.env, "method": result.method, "optimizer": result.optimizer,
            "method_kwargs": result.method_kwargs, "budget": result.budget,
            "simulated": simulated, "rejected": len(result.candidates) - simulated,
            "best_robustness": best.robustness if best.valid else math.nan,
            "best_evaluation": best.evaluation,
            "robot_caused_found": result.robot_caused_found,
            "first_failure": result.first_failure,
            "iso_exceeded_found": result.iso_exceeded_found,
            "worst_motion": saved[0]["motion_file"] if saved else "",
            "reproduced": all(s["reproduced"] for s in saved) if saved else None,
            "restarts": result.restarts, "wall_time_s": result.wall_time_s, "arm": result.arm}


def falsify_markdown(lines: Sequence[dict[str, Any]], settings: dict[str, Any],
                     figures: Sequence[str] = (), gif: str | None = None) -> str:
    """``falsify.md``'s text."""
    from hri_safety_gym.evaluation.report import markdown_table, report_header

    parts = [*report_header("hri-safety-gym falsification", settings),
             "Each search perturbs the env's own human motion within human limits (palm speed "
             "<= 2 m/s, ISO 13855; palm acceleration <= 16.4 m/s^2; no arm point faster than "
             "3 m/s; shoulder ranges; the arm above the table) and minimises the robustness: "
             "without a robot-caused contact, the smallest clearance (m) between the human and "
             "a robot point that the safe command moved toward it (>= 0); with one, minus the "
             "ISO/TS 15066 transient energy ratio at its worst onset (< 0: the method failed; "
             "< -1: the transient limit exceeded too). Contacts the human makes with a still or "
             "retreating robot are not failures. 'rejected' candidates broke a human limit and "
             "were not simulated; the budget counts them. Every saved motion was replayed from "
             "its file ('replays exactly': the same robustness, bit for bit).", ""]
    cells = []
    for line in lines:
        method = line["method"] + (" " + ",".join(f"{k}={v:g}" if isinstance(v, float)
                                                  else f"{k}={v}"
                                                  for k, v in line["method_kwargs"].items())
                                   if line["method_kwargs"] else "")
        best = line["best_robustness"]
        cells.append({"env": line["env"], "method": method, "optimizer": line["optimizer"],
                      "budget": line["budget"], "simulated": line["simulated"],
                      "rejected (limits)": line["rejected"],
                      "best robustness": "-" if best != best else f"{best:.4g}",
                      "robot-caused contact found": "yes" if line["robot_caused_found"]
                      else "no",
                      "first at evaluation": line["first_failure"] or "-",
                      "ISO transient exceeded": "yes" if line["iso_exceeded_found"] else "no",
                      "worst motion": f"motions/{line['worst_motion']}"
                      if line["worst_motion"] else "-",
                      "replays exactly": {None: "-", True: "yes", False: "NO"}[
                          line["reproduced"]],
                      "wall time (s)": f"{line['wall_time_s']:.0f}"})
    for method in dict.fromkeys(c["method"] for c in cells):
        parts += [f"## {method}", "",
                  markdown_table([c for c in cells if c["method"] == method], REPORT_COLUMNS), ""]
    if figures:
        parts += ["## Convergence", "", *[f"![convergence]({f})" for f in figures
                                          if f.endswith(".png")], ""]
    if gif:
        parts += ["## Worst case", "", f"![worst case]({gif})", ""]
    return "\n".join(parts)


def saved_motions(directory: str | Path) -> list[dict[str, Any]]:
    """The sidecars (with ``path``: the motion file's full path) of the motions saved in
    ``directory`` or its ``motions/`` folder, sorted by file name.

    Raises:
        ParameterError: no saved motion there.
    """
    directory = Path(directory)
    found = []
    for folder in (directory, directory / "motions"):
        for sidecar in sorted(folder.glob("*.json")):
            try:
                entry = json.loads(sidecar.read_text())
            except ValueError:
                continue
            if isinstance(entry, dict) and "motion_file" in entry and "env" in entry:
                entry["path"] = str(folder / entry["motion_file"])
                found.append(entry)
    if not found:
        raise ParameterError(f"{directory}: no saved motions (the .json sidecars of "
                             "'hri-safety-gym falsify')")
    return found


def motion_replay_tasks(entries: Iterable[dict[str, Any]], method: str | None = None,
                        controller: str | None = None,
                        allow_superhuman: bool = False) -> list[ReplayTask]:
    """A :class:`~hri_safety_gym.evaluation.falsify.objective.ReplayTask` per saved motion: its
    env, seed and episode length, behind ``method`` (None: the method and keywords it was found
    with); ``allow_superhuman`` replays motions beyond the human limits (marked) instead of
    failing them."""
    return [ReplayTask(e["env"], method or e["method"],
                       () if method else tuple(e.get("method_kwargs", {}).items()),
                       int(e["seed"]), float(e["seconds"]), motion_file=e["path"], index=i,
                       controller=controller, allow_superhuman=allow_superhuman)
            for i, e in enumerate(entries)]
