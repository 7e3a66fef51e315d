"""Smoke tests for users' CI: short, deterministic episodes that fail on safety regressions.

:func:`run_motions` replays the motions ``hri-safety-gym falsify`` saved (``smoke --motions``).

:func:`run_smoke` runs the six test cases and short versions of a few setups (few placements,
fixed seeds, scripted and stochastic humans) with a controller behind a safety method, and checks
every episode against the criteria: no robot-caused contact (the robot's command moving its
contact point into the human; at most ``max_contacts`` such steps), no robot-caused contact over
the ISO/TS 15066 limits (the transient verdict at its onset, the quasi-static force limit after
it), no episode error, and, with a baseline, no completion time more than ``max_slowdown`` worse
than the baseline's. Contacts the human causes (pressing into the robot) do not fail it: their
solver forces against a body that never yields are artefacts, not the method's doing.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hri_safety_gym.envs import SETUP_IDS, TEST_CASE_IDS
from hri_safety_gym.errors import ParameterError, check_range
from hri_safety_gym.evaluation.runner import EpisodeTask, load_controller, run_episode
from hri_safety_gym.methods import resolve_method

SMOKE_ENVS = (*TEST_CASE_IDS, *SETUP_IDS[:2])
"""The default smoke envs: every test case and setups 1 and 2 (much interaction), each at its
latest version."""

SETUP_PLACEMENTS = 5
"""Placements of a smoke setup episode (30 in the full task)."""

SETUP_SECONDS = 60.0
"""Time limit of a smoke setup episode (s)."""


@dataclass
class SmokeResult:
    """The rows of a smoke run and the criteria it failed (one line each)."""

    rows: list[dict[str, Any]]
    failures: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """True when no criterion failed."""
        return not self.failures

    def table(self) -> str:
        """A compact text table of the episodes."""
        lines = [f"{'env':10s} {'human':10s} seed {'time s':>7s} {'robot':>5s} {'human':>5s} "
                 f"{'ISO':>3s} {'peak N':>7s} {'min d m':>7s} status"]
        for r in self.rows:
            lines.append(f"{r['env']:10s} {r['human']:10s} {r['seed']:4} "
                         f"{_num(r['completion_time_s']):7.2f} {r['contacts_robot_caused']!s:>5} "
                         f"{r['contacts_human_caused']!s:>5} {r['iso_exceedance_steps']!s:>3} "
                         f"{_num(r['peak_robot_caused_force_n']):7.0f} "
                         f"{_num(r['min_distance_m']):7.3f} {r['status']}"
                         + (" (superhuman motion)" if r.get("superhuman_motion") == 1 else ""))
        lines.append("robot / human: robot- / human-caused contact steps; ISO: robot-caused "
                     "steps over the ISO/TS 15066 limits; peak N: peak robot-caused solver force")
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        """The result as plain data."""
        return {"passed": self.passed, "failures": self.failures, "rows": self.rows}


def _num(value: Any) -> float:
    return float(value) if value not in ("", None) else float("nan")


def _key(row: dict[str, Any]) -> str:
    return f"{row['env']}|{row['human']}|{row['seed']}"


def smoke_tasks(method: str, envs: Sequence[str], seeds: Sequence[int],
                policy: str | None = None) -> list:
    """The smoke episodes: every env x seed; setups with scripted and stochastic humans."""

    tasks = []
    for env_id in envs:
        setup = "/Setup" in env_id
        kwargs = {"n_placements": SETUP_PLACEMENTS, "max_episode_seconds": SETUP_SECONDS} \
            if setup else {}
        for human in (("scripted", "stochastic") if setup else ("scripted",)):
            tasks += [EpisodeTask(env_id, method, i, seed, human, policy=policy,
                                  env_kwargs=kwargs)
                      for i, seed in enumerate(seeds)]
    return tasks


def run_smoke(controller: Any = None, method: str = "M-4", envs: Sequence[str] = SMOKE_ENVS,
              seeds: Sequence[int] = (0,), baseline: str | Path | dict | None = None,
              max_contacts: int = 0, max_slowdown: float = 0.10, policy: str | None = None,
              controller_spec: str | None = None) -> SmokeResult:
    """Run the smoke episodes in this process and check them.

    Args:
        controller: a callable ``obs -> action`` or an object with SB3's ``predict``; None: the
            saved ``policy``, the ``controller_spec`` or the scripted policy.
        method: the safety method the controller runs behind (a method spec of
            :func:`~hri_safety_gym.methods.make_method`).
        envs: the env ids to run.
        seeds: the seeds of the episodes of each env.
        baseline: a file of :func:`write_baseline` (or its dict) to compare completion times with.
        max_contacts: robot-caused contact steps allowed per episode.
        max_slowdown: allowed completion-time increase over the baseline (fraction).
        policy: path of a saved SB3 policy; controller_spec: ``"package.module:attribute"``
            (:func:`~hri_safety_gym.evaluation.runner.load_controller`).
    """

    resolve_method(method)
    if max_contacts < 0:
        raise ParameterError(f"max_contacts must be >= 0, got {max_contacts}")
    check_range("max_slowdown", max_slowdown, 0.0, 10.0)
    reference = load_baseline(baseline) if baseline is not None else {}
    if controller is None:
        controller = load_controller(controller_spec, policy)  # a bad one fails here, once
    rows = [run_episode(task, controller) for task in smoke_tasks(method, envs, seeds, policy)]
    return SmokeResult(rows, check(rows, method, reference, max_contacts, max_slowdown))


def run_motions(directory: str | Path, controller: Any = None, method: str | None = None,
                max_contacts: int = 0, policy: str | None = None,
                controller_spec: str | None = None,
                allow_superhuman: bool = False) -> SmokeResult:
    """Replay the motions that ``hri-safety-gym falsify`` saved in ``directory`` (or its
    ``motions/``) against a controller, and check every episode with the smoke criteria
    (:func:`check`): found failures as regression tests.

    Each motion runs in its env, with its seed and episode length, behind ``method`` (None:
    the method and keywords it was found with) and the controller (a callable or an object with
    SB3's ``predict``; None: ``policy``, ``controller_spec`` or the scripted robot). The rows
    carry the motion's ``robustness`` now and ``saved_robustness`` as found. A motion beyond
    the human limits fails its episode, unless ``allow_superhuman`` (its row then says
    ``superhuman_motion`` 1).

    Raises:
        ParameterError: no saved motions in ``directory``, a bad method or ``max_contacts``.
    """
    from hri_safety_gym.evaluation.falsify import motion_replay_tasks, replay, saved_motions

    if method is not None:
        resolve_method(method)
    if max_contacts < 0:
        raise ParameterError(f"max_contacts must be >= 0, got {max_contacts}")
    if controller is None:
        controller = load_controller(controller_spec, policy)
    entries = saved_motions(directory)
    rows = []
    tasks = motion_replay_tasks(entries, method, allow_superhuman=allow_superhuman)
    for entry, task in zip(entries, tasks, strict=True):
        row = replay(task, controller)
        row.update(env=Path(entry["path"]).stem,
                   saved_robustness=entry.get("robustness"))
        for key in ("completion_time_s", "contacts_robot_caused", "contacts_human_caused",
                    "iso_exceedance_steps", "peak_robot_caused_force_n", "min_distance_m"):
            row.setdefault(key, "")
        rows.append(row)
    label = method or "as found"
    return SmokeResult(rows, check(rows, label, {}, max_contacts, 0.0))


def check(rows: Sequence[dict[str, Any]], method: str, baseline: dict[str, float],
          max_contacts: int, max_slowdown: float) -> list[str]:
    """One line per failed criterion per episode."""
    failures = []
    for r in rows:
        where = f"{r['env']} ({method}, {r['human']} human, seed {r['seed']})"
        if r["status"] != "ok":
            failures.append(f"{where}: episode error: {r['error'].split(' | ')[0]}")
            continue
        if int(r["contacts_robot_caused"]) > max_contacts:
            failures.append(f"{where}: {r['contacts_robot_caused']} robot-caused contact steps "
                            f"(max {max_contacts})")
        if int(r["iso_exceedance_steps"]) > 0:
            failures.append(f"{where}: robot-caused contacts over the ISO/TS 15066 limits: "
                            f"{r['iso_transient_exceedances']} transient (at the onset, "
                            f"peak relative speed {_num(r['peak_relative_speed_mps']):.2f} m/s, "
                            f"energy up to {_num(r['max_energy_ratio']):.2f} x the limit), "
                            f"{r['iso_quasi_static_exceedances']} quasi-static steps (peak "
                            f"robot-caused solver force {_num(r['peak_robot_caused_force_n']):.0f}"
                            " N)")
        reference = baseline.get(_key(r))
        if reference is not None and _num(r["completion_time_s"]) > reference * (1 + max_slowdown):
            slower = _num(r["completion_time_s"]) / reference - 1.0
            failures.append(f"{where}: completion time {_num(r['completion_time_s']):.2f} s is "
                            f"{100 * slower:.0f}% slower than the baseline {reference:.2f} s "
                            f"(max {100 * max_slowdown:.0f}%)")
    return failures


def write_baseline(result: SmokeResult, path: str | Path) -> Path:
    """Save the completion times of a smoke run as the baseline of later runs (JSON)."""
    path = Path(path)
    times = {_key(r): _num(r["completion_time_s"]) for r in result.rows if r["status"] == "ok"}
    path.write_text(json.dumps({"completion_time_s": times}, indent=2, sort_keys=True) + "\n")
    return path


def load_baseline(baseline: str | Path | dict) -> dict[str, float]:
    """Completion times by episode from a baseline file (or its dict).

    Raises:
        ParameterError: a file that is missing or not a baseline.
    """
    if isinstance(baseline, dict):
        data = baseline
    else:
        path = Path(baseline)
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as err:
            raise ParameterError(f"baseline {path}: cannot read it ({err})") from None
    times = data.get("completion_time_s") if isinstance(data, dict) else None
    if not isinstance(times, dict):
        raise ParameterError(f"baseline {baseline}: no 'completion_time_s' table; write one with "
                             "--write-baseline")
    return {str(k): float(v) for k, v in times.items()}
