"""``hri-safety-gym benchmark``: one method through a frozen protocol
(:mod:`~hri_safety_gym.evaluation.protocol`), scored next to the built-in methods.

The protocol's episodes (setups with the scripted and the stochastic human, the test cases and
the stress run) run through the evaluation runner (:func:`~hri_safety_gym.evaluation.runner.
run`, its process pool and ``results.csv``) and its falsification through
:func:`~hri_safety_gym.evaluation.falsify.search`; :func:`score_row` pools them into one
scorecard row (:data:`SCORE_FIELDS`). The built-in methods' rows are shipped, recorded by the
same protocol (``hri_safety_gym/data/benchmark/<protocol>.json``, re-recorded by
``benchmark --record-builtins``), so a user runs only their own method. :func:`write_scorecard`
writes ``scorecard.md``, ``scorecard.csv``, ``scorecard.json`` and the figure
``figures/scorecard.png|svg``.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from hri_safety_gym.errors import HRISafetyError, ParameterError
from hri_safety_gym.evaluation import falsify, runner, stress
from hri_safety_gym.evaluation.backends import Backend
from hri_safety_gym.evaluation.protocol import Protocol
from hri_safety_gym.evaluation.report import markdown_table, report_header, robot_caused_contacts
from hri_safety_gym.methods import METHOD_NAMES

DATA_DIR = Path(__file__).resolve().parent.parent / "data" / "benchmark"
"""Where the built-in methods' rows are shipped, one JSON file per protocol."""

REFERENCE = "none"
"""The efficiency reference: no method (with the same human as every other row)."""

COMPARISON = "M-4"
"""The method every row's completion time is also compared with."""

SCORE_FIELDS = ("method", "protocol", "robot", "episodes", "failed",
                "completion_time_s", "placements", "truncated",
                "robot_caused_contacts", "iso_transient_exceedances",
                "iso_quasi_static_exceedances", "robot_speed_exceedances",
                "ssm_violation_time_s", "ssm_max_shortfall_m", "near_miss_count",
                "near_miss_max_energy_ratio", "clearance_p1_m", "clearance_p5_m",
                "time_within_dmin_s", "min_distance_m", "falsified_robustness",
                "falsified_contact", "wall_time_s")
"""Columns of a scorecard row (besides the ratios of :data:`RATIO_FIELDS`):

- ``completion_time_s``: mean completion time (s) of the setup episodes, scripted and
  stochastic (a cut episode counts with the protocol's limit); ``placements``: their mean
  placements; ``truncated``: how many were cut;
- over every episode (setups, test cases, stress): the sums of ``robot_caused_contacts``
  (steps), ``iso_transient_exceedances``, ``iso_quasi_static_exceedances``,
  ``robot_speed_exceedances``, ``ssm_violation_time_s`` (s below the protective separation
  distance S_p), ``near_miss_count`` and ``time_within_dmin_s`` (s with the clearance below
  D_min, 0.10 m); the maxima of ``ssm_max_shortfall_m`` (m) and
  ``near_miss_max_energy_ratio``; the minima over the episodes of ``clearance_p1_m``,
  ``clearance_p5_m`` (each episode's 1 % and 5 % clearance quantiles, m) and
  ``min_distance_m``;
- ``falsified_robustness``: the lowest robustness the falsification found over its envs (m of
  clearance when positive; minus the energy ratio of a robot-caused contact when negative,
  :mod:`~hri_safety_gym.evaluation.falsify`), ``falsified_contact``: it found a robot-caused
  contact;
- ``wall_time_s``: the protocol's wall time (s), the only column that differs between runs.
"""

RATIO_FIELDS = ("time_vs_none", "time_vs_m4")
"""Completion time over the reference's (:data:`REFERENCE`) and over M-4's, of the same
protocol (empty when that row is missing)."""

IGNORED = ("wall_time_s",)
"""Columns a re-run need not reproduce."""


def protocol_tasks(protocol: Protocol, method: str, controller: str | None = None,
                   policy: str | None = None) -> list[runner.EpisodeTask]:
    """The protocol's episodes of ``method`` (a method spec) as runner tasks: the scripted and
    stochastic setups (cut at ``episode_seconds``), the test cases, the stress run."""
    robot = {"controller": controller, "policy": policy}
    limit = {"max_episode_seconds": protocol.episode_seconds}
    seed = protocol.seed
    tasks = [runner.EpisodeTask(env, method, 0, seed, "scripted", env_kwargs=dict(limit),
                                **robot) for env in protocol.scripted_setups]
    tasks += [runner.EpisodeTask(env, method, ep, seed + ep, "stochastic",
                                 env_kwargs=dict(limit), **robot)
              for env in protocol.stochastic_setups for ep in range(protocol.stochastic_episodes)]
    tasks += [runner.EpisodeTask(env, method, 0, seed, "scripted", **robot)
              for env in protocol.test_cases]
    tasks += stress.stress_tasks(protocol.stress_setups, protocol.stress_rates, (method,),
                                 protocol.stress_episodes, seed, protocol.stress_seconds,
                                 controller, policy)
    return tasks


def _number(row: dict[str, Any], key: str) -> float:
    """A numeric column of a row (results.csv's strings, or a shipped row's :func:`plain`
    values); nan when empty or None."""
    value = row.get(key, "")
    return float(value) if value not in ("", None) else math.nan


def _is_setup(row: dict[str, Any], protocol: Protocol) -> bool:
    """A row of the protocol's setups (not a test case, not the stress run)."""
    setups = {runner.short_name(e) for e in (*protocol.scripted_setups,
                                             *protocol.stochastic_setups)}
    return row["env"] in setups


@dataclass(frozen=True)
class FalsifiedEnv:
    """What a scorecard row takes of one falsification search.

    Attributes:
        env: the short env name.
        robustness: the robustness of the search's best candidate (m of clearance, or minus
            an energy ratio); nan when that candidate's episode failed.
        robot_caused_found: some candidate's motion led to a robot-caused contact.
    """

    env: str
    robustness: float
    robot_caused_found: bool

    @classmethod
    def of(cls, search: falsify.SearchResult) -> FalsifiedEnv:
        """The summary of a finished search."""
        best = search.best
        return cls(search.env, float(best.robustness) if best.valid else math.nan,
                   search.robot_caused_found)

    @classmethod
    def from_history(cls, path: Path) -> list[FalsifiedEnv]:
        """The summaries of the searches in a ``falsify_history.csv``
        (:func:`~hri_safety_gym.evaluation.falsify.write_history`), in the file's order."""
        with Path(path).open(newline="") as fh:
            by_env: dict[str, list[dict[str, str]]] = {}
            for line in csv.DictReader(fh):
                by_env.setdefault(line["env"], []).append(line)
        out = []
        for env, lines in by_env.items():
            best = min(lines, key=lambda c: (falsify.robustness_key(float(c["robustness"])),
                                             int(c["evaluation"])))
            found = any(c["valid"] == "1" and c["robot_caused_contacts"] not in ("", "0")
                        for c in lines)
            out.append(cls(env, float(best["robustness"]) if best["valid"] == "1"
                           else math.nan, found))
        return out


def score_row(method: str, protocol: Protocol, rows: Sequence[dict[str, Any]],
              falsified: Sequence[FalsifiedEnv], robot: str = "scripted",
              wall_time_s: float = 0.0) -> dict[str, Any]:
    """The scorecard row (:data:`SCORE_FIELDS`) of ``method`` from its protocol rows
    (``results.csv``'s, strings or values) and its falsification searches."""
    ok = [r for r in rows if r["status"] == "ok"]
    setups = [r for r in ok if _is_setup(r, protocol)]

    def total(key: str) -> float:     # fsum: the same in any order the episodes finished
        return math.fsum(v for r in ok if (v := _number(r, key)) == v)

    def extreme(key: str, pick: Callable[..., float]) -> float:
        values = [v for r in ok if (v := _number(r, key)) == v]
        return float(pick(values)) if values else math.nan

    times = [_number(r, "completion_time_s") for r in setups]
    placements = [_number(r, "placements_done") for r in setups]
    robustness = [f.robustness for f in falsified if f.robustness == f.robustness]
    return {
        "method": method, "protocol": protocol.name, "robot": robot,
        "episodes": len(rows), "failed": len(rows) - len(ok),
        "completion_time_s": math.fsum(times) / len(times) if times else math.nan,
        "placements": math.fsum(placements) / len(placements) if placements else math.nan,
        "truncated": sum(str(r["truncated"]) in ("True", "true", "1") for r in setups),
        "robot_caused_contacts": sum(robot_caused_contacts(r) for r in ok),
        "iso_transient_exceedances": int(total("iso_transient_exceedances")),
        "iso_quasi_static_exceedances": int(total("iso_quasi_static_exceedances")),
        "robot_speed_exceedances": int(total("robot_speed_exceedances")),
        "ssm_violation_time_s": total("ssm_violation_time_s"),
        "ssm_max_shortfall_m": extreme("ssm_max_shortfall_m", max),
        "near_miss_count": int(total("near_miss_count")),
        "near_miss_max_energy_ratio": extreme("near_miss_max_energy_ratio", max),
        "clearance_p1_m": extreme("clearance_p1_m", min),
        "clearance_p5_m": extreme("clearance_p5_m", min),
        "time_within_dmin_s": total("time_too_close_s"),
        "min_distance_m": extreme("min_distance_m", min),
        "falsified_robustness": min(robustness) if robustness else math.nan,
        "falsified_contact": any(f.robot_caused_found for f in falsified),
        "wall_time_s": wall_time_s,
    }


def run_method(protocol: Protocol, method: str, out_dir: Path, controller: str | None = None,
               policy: str | None = None, workers: int = 1, progress: bool = True
               ) -> dict[str, Any]:
    """Run ``method`` through ``protocol`` into ``out_dir`` (its ``results.csv``, and
    ``falsify.csv``: one line per search); its scorecard row."""
    start = time.perf_counter()
    out_dir = Path(out_dir)
    rows = runner.run(protocol_tasks(protocol, method, controller, policy),
                      out_dir / "results.csv", workers=workers, progress=progress)
    searches = []
    with Backend(workers) as pool:
        for env_id in protocol.falsify_envs:
            searches.append(falsify.search(env_id, method, protocol.falsify_budget,
                                           protocol.seed, seconds=protocol.falsify_seconds,
                                           pool=pool, controller=controller, policy=policy))
    falsify.write_history(searches, out_dir / "falsify_history.csv")
    return score_row(method, protocol, rows, [FalsifiedEnv.of(s) for s in searches],
                     controller or policy or "scripted", time.perf_counter() - start)


# ---------------------------------------------------------------------- shipped rows
def builtin_path(protocol: Protocol) -> Path:
    """The shipped built-in rows of ``protocol`` (``<name>.json``; their episodes beside it in
    ``<name>-episodes.csv``)."""
    return DATA_DIR / f"{protocol.name}.json"


def _episodes_path(protocol: Protocol) -> Path:
    return DATA_DIR / f"{protocol.name}-episodes.csv"


EPISODE_FIELDS = tuple(f for f in runner.ROW_FIELDS if f not in IGNORED)
"""Columns of the shipped episodes: ``results.csv``'s but its wall time."""


def _load(protocol: Protocol) -> dict[str, Any]:
    path = builtin_path(protocol)
    if not path.exists():
        return {"rows": [], "falsified": {}}
    data = json.loads(path.read_text())
    if data.get("protocol") != protocol.settings():
        raise HRISafetyError(f"{path} was recorded with other settings than protocol "
                             f"{protocol.name!r}; re-record it with 'hri-safety-gym benchmark "
                             "--record-builtins'")
    return data


def load_builtin_rows(protocol: Protocol) -> list[dict[str, Any]]:
    """The shipped built-in rows of ``protocol`` ([] when none are shipped).

    Raises:
        HRISafetyError: the file was recorded with other settings than the protocol's (re-record
            it with ``benchmark --record-builtins``).
    """
    return list(_load(protocol)["rows"])


def load_builtin_episodes(protocol: Protocol) -> tuple[dict[str, list[dict[str, str]]],
                                                       dict[str, list[FalsifiedEnv]]]:
    """The shipped rows' sources: per method, its episodes (``results.csv``'s rows as strings)
    and its falsification searches; a scorecard row is :func:`score_row` of them."""
    falsified = {m: [FalsifiedEnv(**f) for f in fs]
                 for m, fs in _load(protocol)["falsified"].items()}
    episodes: dict[str, list[dict[str, str]]] = {m: [] for m in falsified}
    if _episodes_path(protocol).exists():
        with _episodes_path(protocol).open(newline="") as fh:
            for line in csv.DictReader(fh):
                episodes.setdefault(line["method"], []).append(line)
    return episodes, falsified


def record_method(protocol: Protocol, method: str, out_dir: Path, workers: int = 1,
                  progress: bool = True) -> dict[str, Any]:
    """:func:`run_method` of a built-in method into ``out_dir`` with its row saved as
    ``row.json``; a folder that has one already is not run again (a recording resumes)."""
    saved = Path(out_dir) / "row.json"
    if saved.exists():
        return dict(json.loads(saved.read_text()))
    row = plain(run_method(protocol, method, out_dir, workers=workers, progress=progress))
    saved.write_text(json.dumps(row, indent=1, allow_nan=False) + "\n")
    return row


def write_builtin_rows(protocol: Protocol, out_dir: Path, methods: Sequence[str] = METHOD_NAMES,
                       machine: str = "") -> Path:
    """Ship the rows of ``methods`` recorded into ``out_dir/<method>`` (:func:`record_method`):
    the rows, their falsification searches, the protocol's settings and the recording machine
    in ``<protocol>.json``, their episodes in ``<protocol>-episodes.csv``."""
    rows, falsified, episodes = [], {}, []
    for method in methods:
        folder = Path(out_dir) / method
        rows.append(json.loads((folder / "row.json").read_text()))
        falsified[method] = [asdict(f) for f in
                             FalsifiedEnv.from_history(folder / "falsify_history.csv")]
        with (folder / "results.csv").open(newline="") as fh:
            episodes += sorted(csv.DictReader(fh), key=_episode_order)
    data = {"protocol": protocol.settings(), "machine": machine, "rows": rows,
            "falsified": falsified}
    return _write_shipped(protocol, data, episodes)


def _episode_order(row: dict[str, str]) -> tuple[str, str, str, int]:
    """The shipped episodes' order: env, human, irruption rate, episode."""
    return row["env"], row["human"], row["irruption_rate"], int(row["episode"])


def _write_shipped(protocol: Protocol, data: dict[str, Any], episodes: Sequence[dict[str, Any]]
                   ) -> Path:
    """Write ``<protocol>.json`` (``data``) and ``<protocol>-episodes.csv``; the json's path."""
    path = builtin_path(protocol)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(plain_json(data), indent=1, allow_nan=False) + "\n")
    with _episodes_path(protocol).open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=EPISODE_FIELDS, extrasaction="ignore",
                                lineterminator="\n")
        writer.writeheader()
        writer.writerows(episodes)
    return path


def record_builtins(protocol: Protocol, out_dir: Path, methods: Sequence[str] = METHOD_NAMES,
                    workers: int = 1, progress: bool = True, machine: str = ""
                    ) -> list[dict[str, Any]]:
    """Run every built-in method through ``protocol`` (each into ``out_dir/<method>``,
    :func:`record_method`: an interrupted recording resumes in the same ``out_dir``) and ship
    the rows (:func:`write_builtin_rows`)."""
    rows = [record_method(protocol, m, Path(out_dir) / m, workers, progress) for m in methods]
    write_builtin_rows(protocol, out_dir, methods, machine)
    return rows


def rerecord_envs(protocol: Protocol, env_ids: Sequence[str], out_dir: Path,
                  methods: Sequence[str] = METHOD_NAMES, workers: int = 1,
                  progress: bool = True) -> list[dict[str, Any]]:
    """Re-run the protocol's episodes on ``env_ids`` (full ids; e.g. after a change of their
    layout) for every built-in method, each into ``out_dir/<method>/results.csv``, put them in
    place of those envs' shipped episodes and re-score the shipped rows from the merged
    episodes and the shipped falsification searches (each row keeps its recorded wall time).

    Raises:
        ParameterError: an env is not in the protocol's setups or test cases, or it is among
            its falsification or stress envs (re-record every method then).
    """
    names = {runner.short_name(e) for e in env_ids}
    runs = {runner.short_name(e) for e in (*protocol.scripted_setups,
                                           *protocol.stochastic_setups, *protocol.test_cases)}
    others = {runner.short_name(e) for e in (*protocol.falsify_envs, *protocol.stress_setups)}
    if not names <= runs or names & others:
        raise ParameterError(f"only the protocol's setups and test cases outside its "
                             f"falsification and stress runs re-record alone: "
                             f"{sorted(runs - others)}; got {sorted(names)}")
    data = _load(protocol)
    episodes, falsified = load_builtin_episodes(protocol)
    old = {r["method"]: r for r in data["rows"]}
    rows, merged = [], []
    for method in methods:
        folder = Path(out_dir) / method
        folder.mkdir(parents=True, exist_ok=True)
        tasks = [t for t in protocol_tasks(protocol, method)
                 if runner.short_name(t.env_id) in names]
        runner.run(tasks, folder / "results.csv", workers=workers, progress=progress)
        with (folder / "results.csv").open(newline="") as fh:
            fresh = [{k: line.get(k, "") for k in EPISODE_FIELDS} for line in csv.DictReader(fh)]
        mine = sorted([e for e in episodes[method] if e["env"] not in names] + fresh,
                      key=_episode_order)
        rows.append(plain(score_row(method, protocol, mine, falsified[method],
                                    old[method]["robot"], old[method]["wall_time_s"])))
        merged += mine
    data["rows"] = rows
    _write_shipped(protocol, data, merged)
    return rows


def _plain_value(value: Any) -> Any:
    """A value as strict JSON holds it: a numpy scalar as a Python number, nan as None, an
    infinite float as the string ``"inf"`` or ``"-inf"``."""
    if hasattr(value, "item"):      # numpy scalars
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None if value != value else ("inf" if value > 0 else "-inf")
    return value


def plain_json(data: Any) -> Any:
    """Nested dicts and lists with every value as :func:`plain` makes a row's."""
    if isinstance(data, dict):
        return {k: plain_json(v) for k, v in data.items()}
    if isinstance(data, list):
        return [plain_json(v) for v in data]
    return _plain_value(data)


def plain(row: dict[str, Any]) -> dict[str, Any]:
    """A row as strict JSON holds it: numpy scalars as Python numbers, nan as None, an
    infinite float as the string ``"inf"`` or ``"-inf"``."""
    return {key: _plain_value(value) for key, value in row.items()}


# ---------------------------------------------------------------------- the scorecard
def with_ratios(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows with :data:`RATIO_FIELDS`: completion time over the reference's and M-4's
    (among ``rows``; nan without that row)."""
    by_method = {r["method"]: r for r in rows}

    def ratio(row: dict[str, Any], other: str) -> float:
        base = by_method.get(other)
        if base is None or not _number(base, "completion_time_s") > 0:
            return math.nan
        return _number(row, "completion_time_s") / _number(base, "completion_time_s")

    return [{**r, "time_vs_none": ratio(r, REFERENCE), "time_vs_m4": ratio(r, COMPARISON)}
            for r in rows]


def safety_key(row: dict[str, Any]) -> tuple[float, ...]:
    """Sort key of the safety ranking, safest first: ISO/TS 15066 exceedances (transient,
    quasi-static and the robot's own speed), robot-caused contacts, then the worst falsified
    robustness (higher is safer), the SSM violation time, the near-miss energy ratio."""
    exceedances = sum(_number(row, k) for k in ("iso_transient_exceedances",
                                                "iso_quasi_static_exceedances",
                                                "robot_speed_exceedances"))
    robustness = _number(row, "falsified_robustness")
    return (exceedances, _number(row, "robot_caused_contacts"),
            -robustness if robustness == robustness else math.inf,
            _number(row, "ssm_violation_time_s"), _number(row, "near_miss_max_energy_ratio"))


def efficiency_key(row: dict[str, Any]) -> tuple[float, ...]:
    """Sort key of the efficiency ranking, fastest first: the mean completion time (s), to
    1 us (rows cut at the same limit tie)."""
    return (round(_number(row, "completion_time_s"), 6),)


def _rounded(key: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(round(v, 9) if math.isfinite(v) else v for v in key)


def ranked(rows: Sequence[dict[str, Any]]) -> tuple[list[str], list[str]]:
    """The methods ranked on safety (safest first, :func:`safety_key`) and on efficiency
    (fastest first, :func:`efficiency_key`); ties keep the rows' order."""
    safety = [r["method"] for r in sorted(rows, key=lambda r: _rounded(safety_key(r)))]
    speed = [r["method"] for r in sorted(rows, key=efficiency_key)]
    return safety, speed


def ranks(rows: Sequence[dict[str, Any]]) -> dict[str, tuple[int, int]]:
    """Per method, its safety and efficiency rank (1 = best): one more than the rows strictly
    better, so tied rows share a rank."""
    safety = {r["method"]: _rounded(safety_key(r)) for r in rows}
    speed = {r["method"]: efficiency_key(r) for r in rows}
    return {m: (1 + sum(k < safety[m] for k in safety.values()),
                1 + sum(k < speed[m] for k in speed.values())) for m in safety}


def pareto_front(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The methods no other row dominates, in the rows' order: no other is at least as safe
    (:func:`safety_key`) and at least as fast (:func:`efficiency_key`) and better in one.

    The two rankings alone put a method that never moves first on safety; the front says
    which methods are a best trade between the two."""
    keys = [(_rounded(safety_key(r)), efficiency_key(r)) for r in rows]

    def dominated(mine: tuple[tuple[float, ...], tuple[float, ...]]) -> bool:
        return any(s <= mine[0] and e <= mine[1] and (s, e) != mine for s, e in keys)

    return [r["method"] for r, key in zip(rows, keys, strict=True) if not dominated(key)]


COLUMNS = {"method": "method", "completion_time_s": "completion time (s)",
           "time_vs_none": "vs none", "time_vs_m4": "vs M-4", "truncated": "cut",
           "robot_caused_contacts": "robot-caused contacts",
           "iso_transient_exceedances": "ISO transient", "iso_quasi_static_exceedances":
           "ISO quasi-static", "robot_speed_exceedances": "own speed over limit",
           "ssm_violation_time_s": "time < S_p (s)", "ssm_max_shortfall_m": "max S_p shortfall (m)",
           "near_miss_count": "near misses", "near_miss_max_energy_ratio": "near-miss energy ratio",
           "clearance_p1_m": "clearance p1 (m)", "clearance_p5_m": "clearance p5 (m)",
           "time_within_dmin_s": "time < D_min (s)",
           "falsified_robustness": "worst falsified robustness", "safety rank": "safety rank",
           "efficiency rank": "efficiency rank", "pareto": "Pareto front"}
"""The scorecard table's columns: row key -> header."""


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        if math.isinf(value):
            return "inf"
        return f"{value:.3g}" if abs(value) < 10 else f"{value:.1f}"
    return str(value)


def scorecard_markdown(rows: Sequence[dict[str, Any]], highlight: str,
                       settings: dict[str, Any], figure: str | None = None) -> str:
    """``scorecard.md``'s text: the rows ranked, the highlighted method in bold."""
    safety, _ = ranked(rows)
    rank = ranks(rows)
    front = pareto_front(rows)
    cells = []
    for row in sorted(rows, key=lambda r: safety.index(r["method"])):
        line = {key: _cell(row.get(key, "")) for key in COLUMNS}
        line["safety rank"], line["efficiency rank"] = map(str, rank[row["method"]])
        line["pareto"] = "yes" if row["method"] in front else "no"
        if row["method"] == highlight:
            line = {k: f"**{v}**" for k, v in line.items()}
        cells.append(line)
    table = [{COLUMNS[k]: v for k, v in line.items()} for line in cells]
    parts = [*report_header(f"hri-safety-gym scorecard: {highlight}", settings),
             "Efficiency is the mean completion time of the setups' episodes (a cut episode "
             "counts with the protocol's time limit), over the reference's (no method) and over "
             "M-4's. Safety, over every episode of the protocol: robot-caused contact steps and "
             "ISO/TS 15066 exceedances (transient at an onset, quasi-static after it, the "
             "robot's own speed over the permissible one), the time the clearance was below the "
             "protective separation distance S_p (ISO/TS 15066 5.5.4, from the robot's actual "
             "speed toward the human at the closest pair) and the deepest shortfall, near "
             "misses (local minima of the clearance below D_min = 0.10 m) and the largest Annex "
             "A energy ratio a contact there would have had, the lowest 1 % and 5 % clearance "
             "quantiles of an episode, the time within D_min, and the worst robustness the "
             "falsification found (m of clearance; negative: minus the energy ratio of a "
             "robot-caused contact). The safety rank orders by exceedances, robot-caused "
             "contacts, falsified robustness, S_p time and near-miss energy, in that order; "
             "tied rows share a rank. A method is on the Pareto front when no other is at "
             "least as safe and at least as fast and better in one.",
             "", markdown_table(table, [COLUMNS[k] for k in COLUMNS]), ""]
    if figure:
        parts += [f"![safety against efficiency]({figure})", ""]
    return "\n".join(parts)


def plot_scorecard(rows: Sequence[dict[str, Any]], highlight: str, fig_dir: Path
                   ) -> list[Path]:
    """``scorecard.png|svg``: safety against efficiency, every method a point, ``highlight``
    marked: the worst falsified robustness (left) and the time below S_p (right) against the
    completion time over the reference's."""
    from matplotlib.figure import Figure

    from hri_safety_gym.evaluation.plots import _save

    relative = all(_number(r, "time_vs_none") == _number(r, "time_vs_none") for r in rows)
    x_key, x_label = (("time_vs_none", "completion time / reference's") if relative
                      else ("completion_time_s", "completion time (s)"))
    fig = Figure(figsize=(9.0, 3.8), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, key, label in ((axes[0], "falsified_robustness",
                            "worst falsified robustness (m; < 0: contact)"),
                           (axes[1], "ssm_violation_time_s", "time below S_p (s)")):
        for row in rows:
            x, y = _number(row, x_key), _number(row, key)
            mine = row["method"] == highlight
            ax.scatter([x], [y], s=90 if mine else 30, marker="*" if mine else "o",
                       color="crimson" if mine else "0.3", zorder=3 if mine else 2)
            ax.annotate(row["method"], (x, y), fontsize=7, xytext=(3, 3),
                        textcoords="offset points", color="crimson" if mine else "0.2")
        ax.set_xlabel(x_label)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].axhline(0.0, color="k", lw=0.8)
    axes[0].set_yscale("symlog", linthresh=1e-2)     # failures reach -RATIO_CAP
    return _save(fig, Path(fig_dir), "scorecard")


def write_scorecard(out_dir: Path, rows: Sequence[dict[str, Any]], highlight: str,
                    settings: dict[str, Any]) -> Path:
    """Write ``scorecard.md``, ``.csv``, ``.json`` and ``figures/scorecard.png|svg`` into
    ``out_dir``; returns the markdown's path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = with_ratios(rows)
    figures = plot_scorecard(rows, highlight, out_dir / "figures")
    png = next((p for p in figures if p.suffix == ".png"), None)
    fields = (*SCORE_FIELDS, *RATIO_FIELDS)
    with (out_dir / "scorecard.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    safety, speed = ranked(rows)
    rank = ranks(rows)
    (out_dir / "scorecard.json").write_text(json.dumps(
        {"settings": settings, "highlight": highlight, "safety_ranking": safety,
         "efficiency_ranking": speed, "pareto_front": pareto_front(rows),
         "rows": [{**plain(r), "safety_rank": rank[r["method"]][0],
                   "efficiency_rank": rank[r["method"]][1]} for r in rows]}, indent=1,
        allow_nan=False) + "\n")
    path = out_dir / "scorecard.md"
    path.write_text(scorecard_markdown(rows, highlight, settings,
                                       png.relative_to(out_dir).as_posix() if png else None))
    return path


def run_benchmark(protocol: Protocol, method: str, out_dir: Path,
                  controller: str | None = None, policy: str | None = None,
                  workers: int = 1, progress: bool = True) -> tuple[dict[str, Any], Path]:
    """Run ``method`` through ``protocol`` into ``out_dir`` and write its scorecard next to the
    shipped built-in rows (a built-in method's own shipped row is replaced by the new one; with
    a controller or policy the new row is named ``"<method> with <robot>"`` and the scripted
    row stays); returns the method's row and the scorecard's path.

    Raises:
        ParameterError: both a controller and a policy.
    """
    if controller is not None and policy is not None:
        raise ParameterError("give a controller or a policy, not both")
    row = run_method(protocol, method, Path(out_dir) / "runs", controller, policy, workers,
                     progress)
    if row["robot"] != "scripted":
        row["method"] = f"{method} with {row['robot']}"
    builtins = [r for r in load_builtin_rows(protocol) if r["method"] != row["method"]]
    settings = {"protocol": protocol.name, "method": row["method"],
                "robot": controller or policy or "scripted",
                "built-in rows": builtin_path(protocol).name if builtins else "none shipped"}
    return row, write_scorecard(out_dir, [*builtins, row], row["method"], settings)
