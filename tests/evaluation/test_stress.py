"""The stress run: its tasks, its aggregate on synthetic rows, the command on a tiny run."""

from __future__ import annotations

import csv
import math

import pytest

from hri_safety_gym.cli import main
from hri_safety_gym.envs import SETUP_IDS
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation.runner import ROW_FIELDS, finished_keys
from hri_safety_gym.evaluation.stress import (
    STRESS_COLUMNS,
    STRESS_ENVS,
    aggregate,
    stress_markdown,
    stress_tasks,
)


def _row(method: str, rate: float, episode: int, status: str = "ok", env: str = "Setup1",
         **values) -> dict[str, str]:
    """A results.csv row as read back (strings)."""
    row = {k: "" for k in ROW_FIELDS}
    row.update(env=f"{env}-irr{rate:g}", method=method, episode=str(episode), seed=str(episode),
               human="stochastic", irruption_rate=str(rate), status=status)
    if status == "ok":
        row.update(contacts="0", contacts_robot_caused="0", contacts_human_caused="0",
                   contacts_robot_caused_closest="0", iso_transient_exceedances="0",
                   iso_quasi_static_exceedances="0", peak_robot_caused_force_n="0.0",
                   peak_relative_speed_mps="0.0", max_energy_ratio="0.0", min_distance_m="0.1")
    row.update({k: str(v) for k, v in values.items()})
    return row


ROWS = [
    _row("none", 10.0, 0, contacts_robot_caused=4, contacts_human_caused=2,
         contacts_robot_caused_closest=3, iso_transient_exceedances=1,
         iso_quasi_static_exceedances=2, robot_speed_exceedances=1,
         peak_robot_caused_force_n=180.0, peak_relative_speed_mps=0.6, max_energy_ratio=1.5,
         min_distance_m=-0.004, clearance_p1_m=-0.003, ssm_violation_time_s=0.5,
         near_miss_count=3, near_miss_max_energy_ratio=0.25),
    _row("none", 10.0, 1, env="Setup2", contacts_human_caused=7, min_distance_m=0.02),
    _row("none", 30.0, 0, contacts_robot_caused=1, contacts_robot_caused_closest=1,
         peak_robot_caused_force_n=40.0, peak_relative_speed_mps=0.9, max_energy_ratio=0.5,
         min_distance_m=-0.001),
    _row("none", 30.0, 1, status="failed", error="ParameterError: boom | trace"),
    _row("M-4", 30.0, 0, contacts_human_caused=5, min_distance_m=-0.002),
    _row("M-4", 10.0, 0, min_distance_m=0.05),
    _row("M-4", 10.0, 1, status="failed", error="RuntimeError: x"),
    _row("M-4", 10.0, 1, min_distance_m=0.04),      # the failed episode, resumed
]


def test_the_aggregate_pools_envs_per_method_and_rate():
    table = aggregate(ROWS)
    assert list(table) == ["none", "M-4"]                    # the registry's order
    ten, thirty, pooled = table["none"]
    assert ten == {"irruption rate (/min)": 10.0, "episodes": 2, "failed": 0,
                   "episodes with robot-caused contact": 1, "robot-caused contacts": 4,
                   "human-caused contacts": 9, "robot-caused at closest pair": 3,
                   "robot moving into a still human": 0, "ISO transient exceeded": 1,
                   "ISO quasi-static exceeded": 2, "robot's own speed over the limit": 1,
                   "peak robot-caused solver force (N)": 180.0,
                   "peak relative speed at onset (m/s)": 0.6, "max energy ratio": 1.5,
                   "min distance (m)": -0.004, "clearance p1 (m)": -0.003,
                   "time below S_p (s)": 0.5, "near misses": 3,
                   "max near-miss energy ratio": 0.25}
    assert thirty["episodes"] == 2 and thirty["failed"] == 1
    assert thirty["robot-caused contacts"] == 1 and thirty["human-caused contacts"] == 0
    assert thirty["peak relative speed at onset (m/s)"] == 0.9
    assert pooled["irruption rate (/min)"] == "all"
    assert (pooled["episodes"], pooled["failed"]) == (4, 1)
    assert pooled["episodes with robot-caused contact"] == 2
    assert (pooled["robot-caused contacts"], pooled["human-caused contacts"]) == (5, 9)
    assert pooled["robot-caused at closest pair"] == 4
    assert (pooled["ISO transient exceeded"], pooled["ISO quasi-static exceeded"]) == (1, 2)
    assert pooled["robot's own speed over the limit"] == 1
    assert pooled["peak robot-caused solver force (N)"] == 180.0
    assert pooled["peak relative speed at onset (m/s)"] == 0.9
    assert pooled["max energy ratio"] == 1.5
    assert pooled["min distance (m)"] == -0.004
    m4_ten, m4_thirty, m4_all = table["M-4"]                 # rates ascending, then all
    assert m4_ten["irruption rate (/min)"] == 10.0
    assert (m4_ten["episodes"], m4_ten["failed"]) == (2, 0)  # the resumed row replaces the failed
    assert m4_ten["min distance (m)"] == 0.04
    assert m4_thirty["human-caused contacts"] == 5
    assert m4_all["robot-caused contacts"] == 0 and m4_all["max energy ratio"] == 0.0
    assert m4_all["min distance (m)"] == -0.002


def test_a_rate_with_only_failed_episodes_and_the_markdown():
    table = aggregate([_row("GVM-SI", 60.0, 0, status="failed", error="ParameterError: cap")])
    (line, pooled), = table.values()
    assert pooled["episodes"] == 1
    assert (line["episodes"], line["failed"]) == (1, 1)
    assert line["robot-caused contacts"] == 0 and math.isnan(line["min distance (m)"])
    text = stress_markdown(aggregate(ROWS), {"seeds": "0..1"}, ["Setup1 none: boom"])
    assert "## none" in text and "## M-4" in text and "## Failed episodes" in text
    assert "| " + " | ".join(STRESS_COLUMNS) + " |" in text
    assert ("| 10 | 2 | 0 | 1 | 4 | 9 | 3 | 0 | 1 | 2 | 1 | 180 | 0.60 | 1.50 | -0.004 | -0.003 "
            "| 0.50 | 3 | 0.25 |") in text
    assert ("| all | 4 | 1 | 2 | 5 | 9 | 4 | 0 | 1 | 2 | 1 | 180 | 0.90 | 1.50 | -0.004 | -0.003 "
            "| 0.50 | 3 | 0.25 |") in text
    assert ("| 30 | 1 | 0 | 0 | 0 | 5 | 0 | 0 | 0 | 0 | 0 | 0 | 0.00 | 0.00 | -0.002 | - | 0.00 "
            "| 0 | 0 |") in text                            # M-4: no proximity columns read


def test_the_tasks_tell_the_rates_apart():
    tasks = stress_tasks(STRESS_ENVS[:1], (10.0, 30.0), ("none", "M-4"), seeds=2, seed=7,
                         seconds=2.0)
    assert len(tasks) == 8 and len({t.key for t in tasks}) == 8
    first = tasks[0]
    assert first.env_id == SETUP_IDS[0] and first.human == "stochastic" and first.seed == 7
    assert first.env_kwargs == {"irruption_rate": 10.0, "max_episode_seconds": 2.0}
    assert first.name.endswith("-irr10") and tasks[-1].name.endswith("-irr30")
    assert [e.split("/")[-1].split("-")[0] for e in STRESS_ENVS] == [
        "Setup1", "Setup2", "Setup4", "Setup6"]
    for bad in ({"envs": ["HRISafety/" + "TC1-v0"]}, {"rates": (-1.0,)}, {"seeds": 0},
                {"seconds": 0.0}):
        with pytest.raises(ParameterError):
            stress_tasks(**bad)


def test_the_command_on_a_tiny_run_writes_results_and_report(tmp_path, capsys):
    out = tmp_path / "stress"
    args = ["stress", "--envs", "Setup1", "--rates", "30", "--seeds", "1", "--methods",
            "none,M-4", "--seconds", "2", "--workers", "2", "--out", str(out), "--quiet"]
    assert main(args) == 0
    assert "(2 episodes, 0 failed)" in capsys.readouterr().out
    with (out / "results.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [tuple(r) for r in rows[:1]] == [ROW_FIELDS]
    assert sorted(r["method"] for r in rows) == ["M-4", "none"]
    for r in rows:
        assert r["status"] == "ok", r["error"]
        assert r["irruption_rate"] == "30.0" and r["env"].endswith("-irr30")
        assert float(r["completion_time_s"]) == pytest.approx(2.0, abs=0.03)
        assert int(r["contacts"]) == int(r["contacts_robot_caused"]) + int(
            r["contacts_human_caused"])
    text = (out / "stress.md").read_text()
    assert "## none" in text and "## M-4" in text and "| 30 | 1 | 0 |" in text
    assert len(finished_keys(out / "results.csv")) == 2
    assert main([*args, "--resume"]) == 0                      # nothing left to run
    assert "(2 episodes, 0 failed)" in capsys.readouterr().out


def test_bad_arguments_exit_2_with_one_line(capsys):
    assert main(["stress", "--rates", "ten"]) == 2
    assert "--rates" in capsys.readouterr().err
    assert main(["stress", "--envs", "TC1", "--seeds", "1"]) == 2
    assert "stress runs the setups" in capsys.readouterr().err
