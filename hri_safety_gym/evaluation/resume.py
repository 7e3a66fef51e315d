"""Resuming a results folder: the settings its rows were run with, and a cut last row.

``settings.json`` beside ``results.csv`` records, for every task planned into the folder, its
key (env, method, episode, seed) and its settings: everything else that changes its row (the
runner's :func:`~hri_safety_gym.evaluation.runner.task_settings`). A resumed run is refused when
it would mix rows of other settings: a task whose key is recorded with other settings, or a
setting that is one value across the recorded tasks and another across this run's (the sensor of
a run that adds envs). A run killed while writing a row leaves it cut; :func:`repair_tail` drops
it so the next row does not continue it.
"""

from __future__ import annotations

import csv
import json
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hri_safety_gym.errors import HRISafetyError

SETTINGS_FILE = "settings.json"
"""The settings of a results folder's tasks, beside its ``results.csv``."""

Key = tuple[str, str, int, int]
"""A task's key: its env's name in the results, method, episode, seed."""


def repair_tail(results_csv: Path) -> int:
    """Drop a cut last row of ``results_csv`` (the bytes after its last complete record) and say
    so on stderr; returns the bytes dropped (0: the file ends with a whole row)."""
    data = results_csv.read_bytes()
    end = complete_length(data)
    if end < len(data):
        with results_csv.open("r+b") as fh:
            fh.truncate(end)
        print(f"warning: {results_csv}: dropped its cut last row ({len(data) - end} bytes "
              "without a line end); that episode runs again", file=sys.stderr)
    return len(data) - end


def complete_length(data: bytes) -> int:
    """Length of the complete CSV records at the start of ``data``: up to its last line feed
    outside a quoted field (a field may hold line ends; its quotes are doubled)."""
    end = data.rfind(b"\n")
    while end >= 0 and data.count(b'"', 0, end) % 2:
        end = data.rfind(b"\n", 0, end)
    return end + 1


def canonical(settings: Mapping[str, Any]) -> dict[str, Any]:
    """``settings`` as JSON gives it back (tuples as lists, keys sorted; other objects by their
    ``repr``), so that recorded and planned settings compare equal."""
    return json.loads(json.dumps(settings, sort_keys=True, default=repr))


def read_settings(path: Path) -> dict[Key, dict[str, Any]]:
    """The recorded settings of a folder's tasks (empty when ``path`` does not exist).

    Raises:
        HRISafetyError: a file that is not such a record.
    """
    if not path.exists():
        return {}
    try:
        tasks = json.loads(path.read_text())["tasks"]
        return {(t["env"], t["method"], int(t["episode"]), int(t["seed"])): t["settings"]
                for t in tasks}
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise HRISafetyError(f"cannot resume: {path} is not a record of task settings ({err}); "
                             "evaluate into a new --out") from None


def write_settings(path: Path, settings: Mapping[Key, Mapping[str, Any]]) -> None:
    """Write the tasks' settings (atomically: a run killed meanwhile leaves the old file)."""
    tasks = [{"env": k[0], "method": k[1], "episode": k[2], "seed": k[3], "settings": v}
             for k, v in settings.items()]
    part = path.with_name(path.name + ".part")
    part.write_text(json.dumps({"tasks": tasks}, indent=1, sort_keys=True) + "\n")
    os.replace(part, path)


def row_keys(results_csv: Path) -> set[Key]:
    """The keys of every row of ``results_csv``."""
    with results_csv.open(newline="") as fh:
        return {(r["env"], r["method"], int(r["episode"]), int(r["seed"]))
                for r in csv.DictReader(fh)}


def check_resume(results_csv: Path, recorded: Mapping[Key, Mapping[str, Any]],
                 planned: Mapping[Key, Mapping[str, Any]]) -> None:
    """Refuse to resume ``results_csv`` with the ``planned`` tasks' settings when its rows were
    run with other ``recorded`` ones (see the module docstring).

    Raises:
        HRISafetyError: naming the setting that differs, its recorded and its planned value.
    """
    unrecorded = sorted(row_keys(results_csv) - set(recorded))
    if unrecorded:
        raise HRISafetyError(f"cannot resume {results_csv}: {len(unrecorded)} of its rows (e.g. "
                             f"{_task(unrecorded[0])}) have no settings in {SETTINGS_FILE}, so "
                             "what they were run with is unknown; evaluate into a new --out")
    for key, settings in planned.items():
        if key in recorded and recorded[key] != settings:
            raise _mismatch(results_csv, _differences(recorded[key], settings),
                            f"the settings of {_task(key)} differ")
    old, new = shared_settings(recorded.values()), shared_settings(planned.values())
    shared = {name: (old[name], new[name]) for name in sorted(old.keys() & new.keys())
              if old[name] != new[name]}
    if shared:
        raise _mismatch(results_csv, shared, "a setting all its tasks share differs")


def _task(key: Key) -> str:
    return f"{key[0]} {key[1]} episode {key[2]} seed {key[3]}"


def _differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> dict[str, tuple]:
    return {name: (old.get(name), new.get(name)) for name in sorted(old.keys() | new.keys())
            if old.get(name) != new.get(name)}


def shared_settings(settings: Any) -> dict[str, Any]:
    """The settings that have one value across all of ``settings`` (a list of dicts)."""
    values: dict[str, list] = {}
    for entry in settings:
        for name, value in entry.items():
            seen = values.setdefault(name, [])
            if value not in seen:
                seen.append(value)
    return {name: seen[0] for name, seen in values.items() if len(seen) == 1}


def _mismatch(results_csv: Path, differences: Mapping[str, tuple], what: str
              ) -> HRISafetyError:
    text = "; ".join(f"{name} is {old!r} in the results, {new!r} in this run"
                     for name, (old, new) in differences.items())
    return HRISafetyError(f"cannot resume {results_csv}: {what}: {text} (see "
                          f"{SETTINGS_FILE}); resume with the same settings or evaluate into a "
                          "new --out")
