"""Stress run: a stochastic human who keeps reaching into the robot's workspace.

Every (setup, irruption rate, method, seed) is one episode of the evaluation runner
(:func:`hri_safety_gym.evaluation.runner.run`, its process pool and ``results.csv``): the setup's
scripted task behind the method, ``human="stochastic"`` with ``irruption_rate=`` irruptions per
minute (a Poisson process of reaches onto the robot's targets), short episodes
(``max_episode_seconds``). Seed ``seed + i`` gives every method and rate the same task sequence
and human draws. The rate joins the env's name (``Setup1-v1-irr30``, so resuming and the tables
tell the rates apart) and has its own ``irruption_rate`` column.

:func:`aggregate` pools the envs per method and rate (and over all rates): contact steps split
by cause (robot-caused: the robot's command moved its contact point into the human along the
contact normal; human-caused: the rest), the ISO/TS 15066 verdicts of the robot-caused contacts
(transient at the onset, quasi-static after it), the solver forces (MuJoCo's, against a human
who never yields), speeds and energies at the robot-caused onsets, and the closest approach.
:func:`write_stress_report` writes them as ``stress.md``.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hri_safety_gym.envs import SETUP_IDS
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation import runner
from hri_safety_gym.evaluation.report import _method_rank, markdown_table, report_header
from hri_safety_gym.evaluation.runner import EpisodeTask
from hri_safety_gym.methods import resolve_method

STRESS_SETUPS = (1, 2, 4, 6)
"""Setups of the default stress run: same direction, facing, human rotated 45 deg, and the
closest placement (0.49 m)."""

STRESS_ENVS = tuple(SETUP_IDS[i - 1] for i in STRESS_SETUPS)
"""Their env ids (from :data:`hri_safety_gym.envs.SETUP_IDS`, whatever their version)."""

STRESS_RATES = (10.0, 30.0, 60.0)
"""Irruption rates of the default run (per minute)."""

STRESS_METHODS = ("none", "M-3", "M-4", "GVM-SI", "M-4+Withdrawal")
"""Methods of the default run."""

STRESS_SEEDS = 5
"""Episodes (seeds) per env, rate and method of the default run."""

STRESS_SECONDS = 20.0
"""Simulated seconds per episode of the default run (s)."""

ALL_RATES = "all"
"""The rate label of the line pooling every rate."""

STRESS_COLUMNS = ("irruption rate (/min)", "episodes", "failed",
                  "episodes with robot-caused contact", "robot-caused contacts",
                  "human-caused contacts", "robot-caused at closest pair",
                  "robot moving into a still human",
                  "ISO transient exceeded", "ISO quasi-static exceeded",
                  "robot's own speed over the limit",
                  "peak robot-caused solver force (N)", "peak relative speed at onset (m/s)",
                  "max energy ratio", "min distance (m)", "clearance p1 (m)",
                  "time below S_p (s)", "near misses", "max near-miss energy ratio")
"""Columns of a method's table in ``stress.md``."""

_KEYS = {"robot-caused contacts": "contacts_robot_caused",
         "human-caused contacts": "contacts_human_caused",
         "robot-caused at closest pair": "contacts_robot_caused_closest",
         "robot moving into a still human": "actual_push_steps",
         "ISO transient exceeded": "iso_transient_exceedances",
         "ISO quasi-static exceeded": "iso_quasi_static_exceedances",
         "robot's own speed over the limit": "robot_speed_exceedances",
         "near misses": "near_miss_count"}
"""Table columns that are sums of a ``results.csv`` column."""

_PEAKS = {"peak robot-caused solver force (N)": "peak_robot_caused_force_n",
          "peak relative speed at onset (m/s)": "peak_relative_speed_mps",
          "max energy ratio": "max_energy_ratio",
          "max near-miss energy ratio": "near_miss_max_energy_ratio"}
"""Table columns that are maxima of a ``results.csv`` column (0 without ok episodes)."""

_MINIMA = {"min distance (m)": "min_distance_m", "clearance p1 (m)": "clearance_p1_m"}
"""Table columns that are minima of a ``results.csv`` column (nan without ok episodes)."""


def stress_tasks(envs: Sequence[str] = STRESS_ENVS, rates: Sequence[float] = STRESS_RATES,
                 methods: Sequence[str] = STRESS_METHODS, seeds: int = STRESS_SEEDS,
                 seed: int = 0, seconds: float = STRESS_SECONDS, controller: str | None = None,
                 policy: str | None = None) -> list:
    """Every (env, rate, method, episode) as an :class:`~hri_safety_gym.evaluation.runner.
    EpisodeTask`; episode ``i`` has seed ``seed + i``. ``methods`` are method specs
    (:func:`~hri_safety_gym.methods.make_method`); ``controller`` and ``policy`` drive the
    robot instead of the scripted policy
    (:func:`~hri_safety_gym.evaluation.runner.load_controller`).

    Raises:
        ParameterError: an env that is not a setup, a rate below 0, seeds below 1, seconds
            not positive, a method spec that cannot be imported.
        UnknownNameError: an unknown method name.
    """

    for env_id in envs:
        if env_id not in SETUP_IDS:
            raise ParameterError(f"stress runs the setups (a stochastic human), got {env_id}; "
                                 f"valid: {', '.join(SETUP_IDS)}")
    if any(not rate >= 0.0 for rate in rates) or not rates:
        raise ParameterError(f"irruption rates must be >= 0 per minute, got {list(rates)}")
    if seeds < 1:
        raise ParameterError(f"seeds must be >= 1, got {seeds}")
    if not seconds > 0.0:
        raise ParameterError(f"seconds must be > 0, got {seconds}")
    for method in methods:
        resolve_method(method)
    return [EpisodeTask(env_id, method, ep, seed + ep, "stochastic", controller=controller,
                        policy=policy, env_kwargs={"irruption_rate": float(rate),
                                                   "max_episode_seconds": float(seconds)})
            for env_id in envs for rate in rates for method in methods for ep in range(seeds)]


def check_rates(env_id: str, rates: Sequence[float]) -> None:
    """Build ``env_id`` once per rate so that a rate the stochastic human refuses fails before
    the run, with the env's message (the rate's range is the env's to set).

    Raises:
        ParameterError: from the env.
    """
    import gymnasium as gym


    for rate in rates:
        gym.make(env_id, human="stochastic", irruption_rate=float(rate),
                 max_episode_seconds=1.0).close()


def _number(row: dict[str, Any], key: str) -> float:
    value = row.get(key, "")
    return float(value) if value not in ("", None) else float("nan")


def _rate(row: dict[str, Any]) -> float | str:
    value = _number(row, "irruption_rate")
    return value if value == value else "-"


def _line(rate: float | str, runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in runs if r["status"] == "ok"]
    line: dict[str, Any] = {"irruption rate (/min)": rate, "episodes": len(runs),
                            "failed": len(runs) - len(ok),
                            "episodes with robot-caused contact": sum(
                                _number(r, "contacts_robot_caused") > 0 for r in ok)}
    def values(key: str) -> list[float]:
        # an older results.csv may lack a column (nan): it counts nothing
        return [v for r in ok if (v := _number(r, key)) == v]

    for column, key in _KEYS.items():
        line[column] = int(sum(values(key)))
    for column, key in _PEAKS.items():
        line[column] = max(values(key), default=0.0)
    for column, key in _MINIMA.items():
        line[column] = min(values(key), default=float("nan"))
    line["time below S_p (s)"] = math.fsum(values("ssm_violation_time_s"))
    return line


def _latest(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per task (env, method, episode, seed): a failed episode that ``--resume`` ran
    again appears twice in ``results.csv``; its ok row wins, else its last."""
    latest: dict[tuple, dict[str, Any]] = {}
    for row in rows:
        key = (row["env"], row["method"], str(row["episode"]), str(row["seed"]))
        if key not in latest or row["status"] == "ok" or latest[key]["status"] != "ok":
            latest[key] = row
    return list(latest.values())


def aggregate(rows: Sequence[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """Per method (the registry's order), one line per irruption rate (ascending) and one over
    all rates (``"all"``), the envs pooled.

    Counts (ints, over the ok episodes): ``episodes``, ``failed``, ``episodes with robot-caused
    contact`` and the sums of the contact steps and ISO/TS 15066 exceedances; maxima (floats,
    0 without ok episodes): the peak robot-caused solver force (N), the peak relative speed at a
    robot-caused onset (m/s), the max energy ratio (energy / limit); the min distance (m, nan
    without ok episodes). Rows are :func:`~hri_safety_gym.evaluation.runner.run`'s or
    ``results.csv``'s (strings); a row without an irruption rate has the rate ``"-"``; a task
    in several rows (retried by resume) counts once, by its ok row.
    """

    groups: dict[str, dict[float | str, list[dict[str, Any]]]] = defaultdict(
        lambda: defaultdict(list))
    for row in _latest(rows):
        groups[row["method"]][_rate(row)].append(row)
    out: dict[str, list[dict[str, Any]]] = {}
    for method in sorted(groups, key=_method_rank):
        by_rate = groups[method]
        rates = sorted(by_rate, key=lambda r: (isinstance(r, str), r if not isinstance(r, str)
                                                else 0.0))
        out[method] = [_line(rate, by_rate[rate]) for rate in rates]
        out[method].append(_line(ALL_RATES, [r for rate in rates for r in by_rate[rate]]))
    return out


def _cell(value: Any, column: str) -> str:
    if isinstance(value, str):
        return value
    if column == "irruption rate (/min)":
        return f"{value:g}"
    if isinstance(value, int):
        return str(value)
    if math.isnan(value):
        return "-"
    if math.isinf(value):
        return "inf"
    if column == "peak robot-caused solver force (N)":
        return f"{value:.0f}"
    if column == "max near-miss energy ratio":
        return f"{value:.3g}"
    return f"{value:.3f}" if column in _MINIMA else f"{value:.2f}"


def stress_markdown(table: dict[str, list[dict[str, Any]]], settings: dict[str, Any],
                    failures: Sequence[str] = ()) -> str:
    """``stress.md``'s text: the settings, what the columns mean, one table per method, the
    failed episodes."""

    parts = [*report_header("hri-safety-gym stress run", settings),
             "A stochastic human reaches into the robot's workspace at the given irruption rate "
             "(per minute); the envs are pooled. Contacts count control steps: robot-caused when "
             "the robot's command moved its contact point into the human along the contact "
             "normal (faster than 0.01 m/s), human-caused otherwise; 'at closest pair' is "
             "robot-caused at the step's deepest contact. Only robot-caused contacts are judged "
             "against ISO/TS 15066: 'transient' counts robot-caused onsets whose Annex A "
             "transient verdict (energy, permissible relative speed) exceeded, 'quasi-static' "
             "the robot-caused steps after the onset whose force is over the region's "
             "quasi-static limit. Forces are MuJoCo's solver forces against a human who never "
             "yields. Relative speed and energy ratio (energy / its limit; inf into a region "
             "where no transient contact is permitted) are the maxima over robot-caused onsets, "
             "0 without any. Distances in m. The proximity columns need no contact: 'clearance "
             "p1' is the lowest episode's 1 % clearance quantile, 'time below S_p' the time the "
             "clearance was below the ISO/TS 15066 protective separation distance, 'near "
             "misses' the approaches within D_min (0.10 m) and their largest Annex A energy "
             "ratio had they touched.", ""]
    for method, lines in table.items():
        cells = [{c: _cell(line[c], c) for c in STRESS_COLUMNS} for line in lines]
        parts += [f"## {method}", "", markdown_table(cells, STRESS_COLUMNS), ""]
    if failures:
        parts += ["## Failed episodes", "", *[f"- {f}" for f in failures], ""]
    return "\n".join(parts)


def write_stress_report(out_dir: Path, rows: Sequence[dict[str, Any]],
                        settings: dict[str, Any]) -> Path:
    """Write ``out_dir/stress.md`` from the rows (see :func:`stress_markdown`)."""
    failures = [f"{r['env']} {r['method']} episode {r['episode']}: "
                f"{str(r.get('error', '')).split(' | ')[0]}"
                for r in rows if r["status"] != "ok"]
    path = Path(out_dir) / "stress.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(stress_markdown(aggregate(rows), settings, failures))
    return path


def run_stress(out_dir: Path, envs: Sequence[str] = STRESS_ENVS,
               rates: Sequence[float] = STRESS_RATES, methods: Sequence[str] = STRESS_METHODS,
               seeds: int = STRESS_SEEDS, seed: int = 0, seconds: float = STRESS_SECONDS,
               workers: int = 2, resume: bool = False, progress: bool = True,
               controller: str | None = None, policy: str | None = None
               ) -> tuple[dict[str, list[dict[str, Any]]], Path]:
    """Run the stress episodes into ``out_dir/results.csv`` (resumable) and write
    ``out_dir/stress.md``; returns the :func:`aggregate` of every row in the file and the
    report's path.

    Raises:
        ParameterError: bad settings, or a rate the env refuses (checked before the run).
    """

    tasks = stress_tasks(envs, rates, methods, seeds, seed, seconds, controller, policy)
    check_rates(envs[0], rates)
    out_dir = Path(out_dir)
    runner.run(tasks, out_dir / "results.csv", workers=workers, resume=resume,
               progress=progress)
    rows = runner.read_results(out_dir / "results.csv")
    settings = {"envs": ",".join(runner.short_name(e) for e in envs),
                "irruption rates": ",".join(f"{r:g}" for r in rates),
                "methods": ",".join(methods), "seeds": f"{seed}..{seed + seeds - 1}",
                "episode": f"{seconds:g} s", "human": "stochastic",
                "robot": controller or policy or "scripted"}
    return aggregate(rows), write_stress_report(out_dir, rows, settings)
