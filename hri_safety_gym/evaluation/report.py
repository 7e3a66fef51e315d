"""The evaluation report: tables of the episode metrics per env and method, and the figures."""

from __future__ import annotations

import re
import statistics
from collections import defaultdict
from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from hri_safety_gym.errors import HRISafetyError
from hri_safety_gym.evaluation.resume import SETTINGS_FILE, read_settings, shared_settings
from hri_safety_gym.methods import METHOD_NAMES

SUMMARY_COLUMNS = ("method", "episodes", "failed", "completion time (s)", "placements",
                   "truncated", "robot-caused contacts", "ISO/TS 15066 exceeded (robot-caused)",
                   "max energy ratio", "max quasi-static ratio", "human-caused contacts",
                   "min distance (m)", "time < D_min (s)", "clearance p1 (m)",
                   "time < S_p (s)", "max S_p shortfall (m)", "near misses",
                   "max near-miss energy ratio", "time stopped (s)", "mean scaler",
                   "peak robot-caused solver force (N)", "peak solver force (N)")


_TRUE = ("True", "true", "1", True)
"""How a true flag reads in ``results.csv`` rows (strings) and in-memory rows."""


def _method_rank(method: str) -> int:
    """Position of a method in the registry (unknown names last)."""

    return METHOD_NAMES.index(method) if method in METHOD_NAMES else len(METHOD_NAMES)


def _env_rank(env: str) -> tuple[int, str]:
    """Sort key of env names: Setup2 before Setup10."""
    return len(env), env


def _float(row: dict[str, Any], key: str) -> float:
    value = row.get(key, "")
    return float(value) if value not in ("", None) else float("nan")


def _mean_std(values: Sequence[float]) -> str:
    values = [v for v in values if v == v]
    if not values:
        return "-"
    if len(values) == 1:
        return f"{values[0]:.1f}"
    return f"{statistics.fmean(values):.1f} ± {statistics.stdev(values):.1f}"


def _count(row: dict[str, Any], key: str) -> int:
    """An integer column of a row (0 when empty)."""
    value = _float(row, key)
    return int(value) if value == value else 0


def robot_caused_contacts(row: dict[str, Any]) -> int:
    """Robot-caused contact steps of a row; a ``results.csv`` of an older version has
    ``contacts_robot_moving`` (blamed by speed) instead."""
    if row.get("contacts_robot_caused", "") in ("", None):
        return _count(row, "contacts_robot_moving")
    return _count(row, "contacts_robot_caused")


def _max_of(rows: Sequence[dict[str, Any]], key: str) -> str:
    """The largest value of a column over rows, 2 decimals ("-" when no row has it)."""
    values = [v for r in rows if (v := _float(r, key)) == v]
    return f"{max(values):.2f}" if values else "-"


def _min_of(rows: Sequence[dict[str, Any]], key: str) -> str:
    """The smallest value of a column over rows, 3 decimals ("-" when no row has it)."""
    values = [v for r in rows if (v := _float(r, key)) == v]
    return f"{min(values):.3f}" if values else "-"


def summary_rows(rows: Sequence[dict[str, Any]]) -> dict[str, list[dict[str, str]]]:
    """Per env, one summary line per method (methods in the registry's order)."""
    groups: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        groups[row["env"]][row["method"]].append(row)
    out: dict[str, list[dict[str, str]]] = {}
    for env, methods in groups.items():
        lines = []
        for method, runs in sorted(methods.items(), key=lambda item: _method_rank(item[0])):
            ok = [r for r in runs if r["status"] == "ok"]
            peak = max([_float(r, "peak_contact_force_n") for r in ok], default=0.0)
            peak_caused = max([_float(r, "peak_robot_caused_force_n") for r in ok], default=0.0)
            caused = sum(robot_caused_contacts(r) for r in ok)
            closest = min([_float(r, "min_distance_m") for r in ok], default=float("nan"))
            lines.append({
                "method": method, "episodes": str(len(runs)),
                "failed": str(len(runs) - len(ok)),
                "completion time (s)": _mean_std([_float(r, "completion_time_s") for r in ok]),
                "placements": _mean_std([_float(r, "placements_done") for r in ok]),
                "truncated": str(sum(r["truncated"] in _TRUE for r in ok)),
                "robot-caused contacts": str(caused),
                "human-caused contacts": str(sum(_count(r, "contacts") for r in ok) - caused),
                "max energy ratio": _max_of(ok, "max_energy_ratio"),
                "max quasi-static ratio": _max_of(ok, "max_quasi_static_ratio"),
                "peak robot-caused solver force (N)": f"{peak_caused:.0f}"
                if peak_caused == peak_caused else "-",
                "peak solver force (N)": f"{peak:.0f}",
                "ISO/TS 15066 exceeded (robot-caused)": str(sum(r["iso_limit_exceeded"] in _TRUE
                                                                for r in ok)),
                "min distance (m)": f"{closest:.3f}",
                "time < D_min (s)": _mean_std([_float(r, "time_too_close_s") for r in ok]),
                "clearance p1 (m)": _min_of(ok, "clearance_p1_m"),
                "time < S_p (s)": _mean_std([_float(r, "ssm_violation_time_s") for r in ok]),
                "max S_p shortfall (m)": _max_of(ok, "ssm_max_shortfall_m"),
                "near misses": str(sum(_count(r, "near_miss_count") for r in ok)),
                "max near-miss energy ratio": _max_of(ok, "near_miss_max_energy_ratio"),
                "time stopped (s)": _mean_std([_float(r, "time_stopped_s") for r in ok]),
                "mean scaler": (f"{statistics.fmean([_float(r, 'mean_scale') for r in ok]):.2f}"
                                if ok else "-"),
            })
        out[env] = lines
    return out


def completion_overview(rows: Sequence[dict[str, Any]], prefix: str = "Setup"
                        ) -> tuple[list[dict[str, str]], list[str]]:
    """Task completion time (s, mean ± std of the ok episodes, "(k/n cut)" when k of n were
    truncated at the time limit) of every env whose name starts with ``prefix`` (rows) and
    method (columns, the registry's order): the table of Fig. 3.25 / 4.14. Returns the table's
    rows and its columns."""
    cells: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        if row["env"].startswith(prefix) and row["status"] == "ok":
            cells[row["env"]][row["method"]].append(row)
    methods = sorted({m for per_env in cells.values() for m in per_env}, key=_method_rank)
    table = []
    for env in sorted(cells, key=_env_rank):
        line = {"env": env}
        for method in methods:
            runs = cells[env].get(method, [])
            cut = sum(r["truncated"] in _TRUE for r in runs)
            text = _mean_std([_float(r, "completion_time_s") for r in runs])
            line[method] = text + (f" ({cut}/{len(runs)} cut)" if cut else "")
        table.append(line)
    return table, ["env", *methods]


def markdown_table(rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> str:
    """Rows as a GitHub markdown table."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(str(r[c]) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


STALL_COLUMNS = ("env", "method", "fast-forwarded", "found periodic at (s)", "placements")


def _stalled_section(rows: Sequence[dict[str, Any]]) -> list[str]:
    """A table of the episodes that ended in a periodic stall (``fast_forward_s`` > 0), per env
    and method: how many, when the stall was certain (s) and the placements made by then."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        if r["status"] == "ok" and _float(r, "fast_forward_s") > 0:
            groups[r["env"], r["method"]].append(r)
    if not groups:
        return []
    table = []
    for (env, method), runs in sorted(groups.items(), key=lambda kv: (
            *_env_rank(kv[0][0]), _method_rank(kv[0][1]))):
        found = [_float(r, "completion_time_s") - _float(r, "fast_forward_s") for r in runs]
        total = sum(r["env"] == env and r["method"] == method and r["status"] == "ok"
                    for r in rows)
        table.append({"env": env, "method": method, "fast-forwarded": f"{len(runs)}/{total}",
                      "found periodic at (s)": _mean_std(found),
                      "placements": _mean_std([_float(r, "placements_done") for r in runs])})
    count = sum(len(runs) for runs in groups.values())
    return ["## Stalled episodes", "",
            f"{count} episodes fell into a loop that repeated itself exactly, period after "
            "period, without task progress (the robot held back by the scripted human). They "
            "were stepped until that was certain, then their last period was repeated to the "
            "time limit instead of simulated (`fast_forward_s`; `--no-fast-forward` steps them, "
            "with the same metrics).", "", markdown_table(table, STALL_COLUMNS), ""]


def report_header(title: str, settings: dict[str, Any]) -> list[str]:
    """A report's first lines: the title, when it was written (UTC) and the settings."""
    return [f"# {title}", "",
            f"Written {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC. Settings: "
            + ", ".join(f"{k}={v}" for k, v in settings.items()) + ".", ""]


_SETTINGS_LINE = re.compile(r" Settings: (.*)\.$", re.MULTILINE)
_SETTING_NAME = re.compile(r"(?:^|, )([A-Za-z_][\w ]*)=")

TASK_SUMMARY = ("human", "sensor", "policy", "si_params", "fast_forward")
"""The settings :func:`run_settings` takes from ``settings.json`` when they are shared by every
task."""


def run_settings(out_dir: Path) -> dict[str, Any]:
    """The settings of the run in ``out_dir``: those its ``report.md`` records (the line of
    :func:`report_header`), else a summary of the tasks in its ``settings.json`` (envs, methods,
    episodes and the :data:`TASK_SUMMARY` settings every task shares), else
    ``{"settings": "not recorded"}``."""
    out_dir = Path(out_dir)
    report = out_dir / "report.md"
    match = _SETTINGS_LINE.search(report.read_text()) if report.exists() else None
    if match:
        text = match.group(1)
        names = list(_SETTING_NAME.finditer(text))
        ends = [m.start() for m in names[1:]] + [len(text)]
        return {m.group(1): text[m.end():end] for m, end in zip(names, ends, strict=True)}
    try:
        tasks = read_settings(out_dir / SETTINGS_FILE)
    except HRISafetyError:
        tasks = {}
    if not tasks:
        return {"settings": "not recorded"}
    shared = shared_settings(tasks.values())
    return {"envs": ",".join(dict.fromkeys(key[0] for key in tasks)),
            "methods": ",".join(dict.fromkeys(key[1] for key in tasks)),
            "episodes": len({key[2] for key in tasks}),
            **{name: shared[name] for name in TASK_SUMMARY if name in shared}}


def write_report(out_dir: Path, rows: Sequence[dict[str, Any]], settings: dict[str, Any],
                 figures: Sequence[Path] = ()) -> Path:
    """Write ``out_dir/report.md``: settings, one table per env, the figures, the failures."""
    out_dir = Path(out_dir)
    parts = [*report_header("hri-safety-gym evaluation", settings),
             "Completion time is the simulated time at the end of the episode (the task's "
             "completion time when it terminated, the time limit when it truncated); mean ± std "
             "over the episodes. Contacts count control steps with a robot-human contact: "
             "robot-caused when the robot's command or its actual motion moved its contact "
             "point into the human along the contact normal, human-caused otherwise (the human "
             "pressing into the robot). The ISO/TS 15066 column counts the episodes with a "
             "robot-caused contact over its limit (the transient verdict at the contact's "
             "onset, the quasi-static force limit after it); human-caused contacts are not "
             "judged. The energy ratio is Annex A's transferred energy over its limit at a "
             "robot-caused onset, the quasi-static ratio the contact force over the region's "
             "limit after it (above 1: exceeded). The solver-force columns are MuJoCo's "
             "constraint forces against a kinematic human who never yields: not body forces "
             "(they reach kN where a real arm would give way). 'time < S_p' is the time the "
             "clearance was below the ISO/TS 15066 protective separation distance (from the "
             "robot's actual speed toward the human at the closest pair) and the shortfall its "
             "deepest; near misses are the local minima of the clearance below D_min (0.10 m), "
             "with the largest Annex A energy ratio a contact there would have had; clearance "
             "p1 is the lowest 1 % clearance quantile of an episode. Distances in m, forces "
             "in N.",
             ""]
    overview, columns = completion_overview(rows)
    if overview:
        parts += ["## Task completion time (s)", "", markdown_table(overview, columns), ""]
        if any(r.get("method") == "none" and r.get("human") == "none" for r in rows):
            parts += ["The reference column \"none\" ran the setups with no method and no "
                      "human (`human=\"none\"`), as the dissertation's \"no method\" was "
                      "measured (\"no safety method is applied and no human is present\", "
                      "section 3.3.3); every other column has the human.", ""]
    for env, lines in summary_rows(rows).items():
        parts += [f"## {env}", "", markdown_table(lines, SUMMARY_COLUMNS), ""]
    if figures:
        parts += ["## Figures", ""]
        parts += [f"![{p.stem}]({p.relative_to(out_dir).as_posix()})" for p in figures
                  if p.suffix == ".png"]
        parts.append("")
    parts += _stalled_section(rows)
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        parts += ["## Failed episodes", ""]
        parts += [f"- {r['env']} {r['method']} episode {r['episode']}: {r['error']}"
                  for r in failed]
    path = out_dir / "report.md"
    path.write_text("\n".join(parts) + "\n")
    return path
