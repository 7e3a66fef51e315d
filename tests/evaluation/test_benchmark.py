"""The benchmark: frozen protocols, the scorecard's aggregation and ranking by hand, the
shipped built-in rows current with their protocol, and (slow) a re-run reproducing one."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hri_safety_gym.cli import main
from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.evaluation import benchmark, runner
from hri_safety_gym.evaluation.protocol import PROTOCOLS, V1, V1_QUICK, get_protocol
from hri_safety_gym.methods import METHOD_NAMES
from tests.evaluation.test_golden_rows import ABS_TOL, REL_TOL

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "custom_method"


def test_protocols_are_frozen_and_validated():
    with pytest.raises(dataclasses.FrozenInstanceError):
        V1.falsify_budget = 1  # type: ignore[misc]
    with pytest.raises(ParameterError, match="falsify_budget"):
        dataclasses.replace(V1_QUICK, falsify_budget=0)
    with pytest.raises(ParameterError, match="episode_seconds"):
        dataclasses.replace(V1_QUICK, episode_seconds=-1.0)
    with pytest.raises(UnknownNameError, match="did you mean 'v1-quick'"):
        get_protocol("v1-quik")
    assert set(PROTOCOLS) == {"v1", "v1-quick"}
    assert all(env.endswith("-v3") for p in PROTOCOLS.values()
               for env in (*p.scripted_setups, *p.stochastic_setups, *p.test_cases,
                           *p.stress_setups, *p.falsify_envs))


def test_protocol_tasks_of_the_quick_protocol():
    tasks = benchmark.protocol_tasks(V1_QUICK, "M-4")
    assert len(tasks) == 3 + 2 + 6 + 2
    setups = [t for t in tasks if "irruption_rate" not in t.env_kwargs and "/Setup" in t.env_id]
    assert {t.env_kwargs["max_episode_seconds"] for t in setups} == {90.0}
    assert sorted(t.human for t in setups) == ["scripted"] * 3 + ["stochastic"] * 2
    stress = [t for t in tasks if "irruption_rate" in t.env_kwargs]
    assert {t.env_kwargs["max_episode_seconds"] for t in stress} == {10.0}


def _row(env, **values):
    base = {"env": env, "status": "ok", "truncated": "False", "completion_time_s": "8.0",
            "placements_done": "", "contacts_robot_caused": "0"}
    return {**base, **{k: str(v) for k, v in values.items()}}


def _found(robustness, contact=False):
    return benchmark.FalsifiedEnv("TC1-v3", robustness, contact)


def test_score_row_by_hand():
    rows = [_row("Setup1-v3", completion_time_s=40.0, placements_done=30, ssm_violation_time_s=1.0,
                 ssm_max_shortfall_m=0.05, near_miss_count=2, near_miss_max_energy_ratio=0.1,
                 clearance_p1_m=0.08, clearance_p5_m=0.09, time_too_close_s=0.5,
                 min_distance_m=0.07),
            _row("Setup6-v3", completion_time_s=90.0, placements_done=10, truncated=True,
                 contacts_robot_caused=3, iso_transient_exceedances=1,
                 ssm_violation_time_s=0.5, ssm_max_shortfall_m=0.02, near_miss_count=1,
                 near_miss_max_energy_ratio=0.4, clearance_p1_m=0.06, clearance_p5_m=0.1,
                 time_too_close_s=0.25, min_distance_m=0.05),
            _row("TC1-v3", completion_time_s=8.0, contacts_robot_caused=2,
                 iso_quasi_static_exceedances=2, ssm_violation_time_s=0.25,
                 clearance_p1_m=-0.01, min_distance_m=-0.02),
            {"env": "TC2-v3", "status": "failed"}]
    row = benchmark.score_row("mine", V1_QUICK, rows, [_found(0.05), _found(-0.3, True),
                                                       _found(math.nan)])
    assert row["episodes"] == 4 and row["failed"] == 1
    assert row["completion_time_s"] == pytest.approx(65.0)       # setups only: (40 + 90) / 2
    assert row["placements"] == pytest.approx(20.0) and row["truncated"] == 1
    assert row["robot_caused_contacts"] == 5
    assert row["iso_transient_exceedances"] == 1 and row["iso_quasi_static_exceedances"] == 2
    assert row["ssm_violation_time_s"] == pytest.approx(1.75)
    assert row["ssm_max_shortfall_m"] == pytest.approx(0.05)
    assert row["near_miss_count"] == 3 and row["near_miss_max_energy_ratio"] == pytest.approx(0.4)
    assert row["clearance_p1_m"] == pytest.approx(-0.01)
    assert row["clearance_p5_m"] == pytest.approx(0.09)
    assert row["time_within_dmin_s"] == pytest.approx(0.75)
    assert row["min_distance_m"] == pytest.approx(-0.02)
    assert row["falsified_robustness"] == pytest.approx(-0.3)   # the invalid best is not one
    assert row["falsified_contact"] is True
    assert set(benchmark.SCORE_FIELDS) == set(row)
    again = benchmark.score_row("mine", V1_QUICK, rows[::-1], [_found(0.05)])
    assert all(again[k] == row[k] for k in ("completion_time_s", "ssm_violation_time_s",
                                            "time_within_dmin_s"))   # any order of finishing


def test_falsified_envs_of_a_history_file(tmp_path):
    """A search's summary from its history lines: the lowest robustness (the first of equals;
    a failed episode's nan last), nan when that best candidate is invalid, and whether any
    valid candidate had a robot-caused contact."""
    path = tmp_path / "falsify_history.csv"
    path.write_text("env,method,evaluation,generation,robustness,valid,robot_caused_contacts,"
                    "iso_transient_exceeded,min_distance_m,approach_clearance_m,violation\n"
                    "TC1-v3,M-4,1,0,0.2,1,0,,,,0.0\n"
                    "TC1-v3,M-4,2,0,nan,0,,,,,0.0\n"
                    "TC1-v3,M-4,3,0,0.1,1,0,,,,0.0\n"
                    "TC1-v3,M-4,4,0,0.1,1,0,,,,0.0\n"
                    "TC5-v3,M-4,1,0,-0.5,0,3,,,,0.0\n"
                    "TC5-v3,M-4,2,0,0.3,1,2,,,,0.0\n")
    got = benchmark.FalsifiedEnv.from_history(path)
    assert got[0] == benchmark.FalsifiedEnv("TC1-v3", 0.1, False)
    assert got[1].env == "TC5-v3" and math.isnan(got[1].robustness)
    assert got[1].robot_caused_found is True


def _score(method, time_s, contacts=0, robustness=0.1, exceedances=0, ssm=0.0):
    return {"method": method, "completion_time_s": time_s, "robot_caused_contacts": contacts,
            "iso_transient_exceedances": exceedances, "iso_quasi_static_exceedances": 0,
            "robot_speed_exceedances": 0, "falsified_robustness": robustness,
            "ssm_violation_time_s": ssm, "near_miss_max_energy_ratio": 0.0}


def test_ratios_and_rankings_by_hand():
    rows = benchmark.with_ratios([_score("none", 40.0, contacts=50, robustness=-2.0,
                                         exceedances=3),
                                  _score("M-4", 50.0, robustness=0.108),
                                  _score("M-3", 45.0, robustness=0.04),
                                  _score("slow", 100.0, robustness=0.108, ssm=5.0)])
    by = {r["method"]: r for r in rows}
    assert by["M-4"]["time_vs_none"] == pytest.approx(1.25)
    assert by["slow"]["time_vs_m4"] == pytest.approx(2.0)
    safety, speed = benchmark.ranked(rows)
    assert safety == ["M-4", "slow", "M-3", "none"]
    assert speed == ["none", "M-3", "M-4", "slow"]
    assert math.isnan(benchmark.with_ratios([_score("x", 1.0)])[0]["time_vs_none"])
    tied = benchmark.ranks([_score("a", 90.0), _score("b", 90.0 + 1e-9), _score("c", 10.0)])
    assert tied == {"a": (1, 2), "b": (1, 2), "c": (1, 1)}
    # "slow" is as safe as M-4's falsified robustness but has S_p time and is slower: dominated
    assert benchmark.pareto_front(rows) == ["none", "M-4", "M-3"]
    # equal on both keys: neither dominates the other
    assert benchmark.pareto_front([_score("a", 50.0), _score("b", 50.0)]) == ["a", "b"]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3), st.sampled_from([10.0, 20.0,
                                                                                  30.0])),
                min_size=1, max_size=8))
def test_pareto_front_is_the_non_dominated_set(points):
    rows = [_score(f"m{i}", t, contacts=c, exceedances=e) for i, (c, e, t) in enumerate(points)]
    front = set(benchmark.pareto_front(rows))
    safety = {r["method"]: benchmark.safety_key(r) for r in rows}
    speed = {r["method"]: benchmark.efficiency_key(r) for r in rows}

    def dominates(a, b):
        return (safety[a] <= safety[b] and speed[a] <= speed[b]
                and (safety[a], speed[a]) != (safety[b], speed[b]))

    for m in safety:
        beaten = [o for o in safety if dominates(o, m)]
        assert (m in front) == (not beaten)
        assert m in front or any(dominates(f, m) for f in front)


def test_scorecard_files(tmp_path):
    rows = [_score("none", 40.0), _score("mine", 60.0, robustness=math.inf)]
    for r in rows:
        r.update(protocol="v1-quick", clearance_p1_m=math.nan)
    path = benchmark.write_scorecard(tmp_path, rows, "mine", {"protocol": "v1-quick"})
    text = path.read_text()
    assert "| **mine** |" in text and "figures/scorecard.png" in text
    data = json.loads((tmp_path / "scorecard.json").read_text(),
                      parse_constant=lambda c: pytest.fail(f"not strict JSON: {c}"))
    assert data["highlight"] == "mine" and data["rows"][1]["falsified_robustness"] == "inf"
    assert data["pareto_front"] == ["none", "mine"]     # faster / safer: neither dominated
    assert "Pareto front |" in text and text.count("| yes |") + text.count("| **yes** |") == 2
    assert (tmp_path / "scorecard.csv").read_text().splitlines()[0].startswith("method,")
    assert (tmp_path / "figures" / "scorecard.png").stat().st_size > 0


@pytest.mark.parametrize("protocol", [V1_QUICK, V1])
def test_shipped_rows_are_current_with_their_protocol(protocol):
    """The shipped file records this protocol's settings (load_builtin_rows refuses others)
    and a row of every built-in method with the scorecard's columns."""
    data = json.loads(benchmark.builtin_path(protocol).read_text())
    assert data["protocol"] == protocol.settings()
    rows = benchmark.load_builtin_rows(protocol)
    assert [r["method"] for r in rows] == list(METHOD_NAMES)
    for row in rows:
        assert set(row) == set(benchmark.SCORE_FIELDS)
        assert row["protocol"] == protocol.name and row["robot"] == "scripted"
        assert row["failed"] == 0


def test_changed_settings_are_refused(monkeypatch):
    changed = dataclasses.replace(V1_QUICK, falsify_budget=13)
    monkeypatch.setattr(benchmark, "builtin_path", lambda p: benchmark.DATA_DIR
                        / "v1-quick.json")
    with pytest.raises(Exception, match="re-record"):
        benchmark.load_builtin_rows(changed)


def test_cli_refuses_what_it_cannot_run(capsys):
    assert main(["benchmark", "--quick"]) == 2
    assert "needs --method" in capsys.readouterr().err
    assert main(["benchmark", "--quick", "--record-builtins", "--method", "M-4"]) == 2
    assert "--record-builtins" in capsys.readouterr().err
    assert main(["benchmark", "--method", "M-9", "--quick"]) == 2
    assert "did you mean" in capsys.readouterr().err


def _differences(shipped: dict, row: dict) -> dict:
    """Columns of ``row`` that differ from ``shipped`` beyond the golden rows' tolerance (the
    drift MuJoCo shows across CPUs; bit for bit on the recording's CPU), wall time aside."""
    def number(value):
        try:
            return float(value)
        except (TypeError, ValueError):
            return None

    out = {}
    for key in shipped:
        a, b = shipped[key], row[key]
        if key in benchmark.IGNORED or a == b or str(a) == str(b):
            continue
        x, y = number(a), number(b)
        if x is not None and y is not None and (math.isclose(x, y, rel_tol=REL_TOL,
                                                             abs_tol=ABS_TOL)
                                                or (x != x and y != y)):
            continue
        out[key] = (a, b)
    return out


@pytest.mark.parametrize("protocol", [V1_QUICK, V1])
def test_shipped_rows_are_scored_from_their_shipped_episodes(protocol):
    """Every shipped row is score_row of the shipped episodes and searches (every column but
    wall time), so checking the episodes checks the rows."""
    rows = benchmark.load_builtin_rows(protocol)
    episodes, falsified = benchmark.load_builtin_episodes(protocol)
    for shipped in rows:
        method = shipped["method"]
        assert len(falsified[method]) == len(protocol.falsify_envs)
        assert len(episodes[method]) == shipped["episodes"]
        row = benchmark.plain(benchmark.score_row(method, protocol, episodes[method],
                                                  falsified[method]))
        assert not _differences(shipped, row), method


SAMPLE_ENVS = ("TC1-v3", "TC4-v3")
"""The episodes of every built-in method a re-run compares with the shipped ones."""


@pytest.mark.slow
@pytest.mark.parametrize("protocol", [V1_QUICK, V1])
def test_a_rerun_reproduces_every_methods_shipped_episodes(protocol, tmp_path):
    """Every built-in method's test cases TC-1 and TC-4 run again give their shipped episode
    rows, every column but wall time."""
    episodes, _ = benchmark.load_builtin_episodes(protocol)
    tasks = [t for m in METHOD_NAMES for t in benchmark.protocol_tasks(protocol, m)
             if runner.short_name(t.env_id) in SAMPLE_ENVS]
    assert len(tasks) == len(METHOD_NAMES) * len(SAMPLE_ENVS)
    rows = runner.run(tasks, tmp_path / "results.csv", workers=2, progress=False)
    shipped = {(r["env"], r["method"]): r for m in METHOD_NAMES for r in episodes[m]}
    for row in rows:
        want = shipped[(row["env"], row["method"])]
        got = {k: row[k] for k in benchmark.EPISODE_FIELDS}
        assert not _differences(want, got), (row["env"], row["method"])


@pytest.mark.slow
def test_a_rerun_reproduces_the_shipped_row(tmp_path):
    """M-3's quick protocol run again gives its shipped row, every column but wall time."""
    shipped = {r["method"]: r for r in benchmark.load_builtin_rows(V1_QUICK)}["M-3"]
    row = benchmark.plain(benchmark.run_method(V1_QUICK, "M-3", tmp_path, workers=2,
                                               progress=False))
    assert not _differences(shipped, row)


@pytest.mark.slow
def test_benchmark_quick_of_the_example_filters(monkeypatch, tmp_path):
    """The example's filters through ``benchmark --quick``, by spec from its folder: half speed
    makes robot-caused contacts and ranks below M-4 on safety; a stop within 0.2 m makes none
    and is slower than M-4."""
    monkeypatch.chdir(EXAMPLE)
    monkeypatch.delitem(sys.modules, "my_filters", raising=False)
    scores = {}
    for name in ("Half", "StopWithin"):
        out = tmp_path / name
        assert main(["benchmark", "--method", f"my_filters:{name}", "--quick", "--workers",
                     "2", "--quiet", "--out", str(out)]) == 0
        data = json.loads((out / "scorecard.json").read_text())
        scores[name] = ({r["method"]: r for r in data["rows"]}[f"my_filters:{name}"],
                        data["safety_ranking"])
    half, ranking = scores["Half"]
    assert half["robot_caused_contacts"] > 0
    assert ranking.index("my_filters:Half") > ranking.index("M-4")
    stop, _ = scores["StopWithin"]
    assert stop["robot_caused_contacts"] == 0 and stop["time_vs_m4"] > 1.2
    sys.modules.pop("my_filters", None)


def test_a_controllers_row_stands_beside_the_scripted_one(monkeypatch, tmp_path):
    """With a controller the new row is named after it; the shipped scripted row stays."""
    def fake_run(protocol, method, out_dir, controller=None, policy=None, workers=1,
                 progress=True):
        return {**_score(method, 60.0), "robot": controller or policy or "scripted",
                "protocol": protocol.name}

    monkeypatch.setattr(benchmark, "run_method", fake_run)
    row, path = benchmark.run_benchmark(V1_QUICK, "M-4", tmp_path, controller="pkg:drive")
    assert row["method"] == "M-4 with pkg:drive"
    methods = [r["method"] for r in json.loads((tmp_path / "scorecard.json").read_text())["rows"]]
    assert "M-4" in methods and methods[-1] == "M-4 with pkg:drive"
    assert "| **M-4 with pkg:drive** |" in path.read_text()


def test_a_partial_rerecord_refuses_envs_it_cannot_rerun_alone(tmp_path, capsys):
    with pytest.raises(ParameterError, match="re-record alone"):   # falsified and stressed
        benchmark.rerecord_envs(V1, ["HRISafety/Setup1-v3"], tmp_path)
    with pytest.raises(ParameterError, match="re-record alone"):   # not in the protocol
        benchmark.rerecord_envs(V1_QUICK, ["HRISafety/Setup3-v3"], tmp_path)
    assert main(["benchmark", "--quick", "--method", "M-4", "--envs", "Setup3"]) == 2
    assert "--envs goes with --record-builtins" in capsys.readouterr().err


def test_a_partial_rerecord_merges_the_new_episodes_and_rescores(monkeypatch, tmp_path):
    """Re-recording Setup3's episodes of v1 with episodes equal to the shipped ones gives the
    shipped rows and episodes back (the runner replaced by one that writes those episodes)."""
    episodes, _ = benchmark.load_builtin_episodes(V1)
    shipped_rows = benchmark.load_builtin_rows(V1)
    for name in ("v1.json", "v1-episodes.csv"):
        (tmp_path / name).write_bytes((benchmark.DATA_DIR / name).read_bytes())
    monkeypatch.setattr(benchmark, "DATA_DIR", tmp_path)

    def fake_run(tasks, results_csv, workers=1, progress=True):
        method = tasks[0].method
        assert {runner.short_name(t.env_id) for t in tasks} == {"Setup3-v3"}
        rows = [e for e in episodes[method] if e["env"] == "Setup3-v3"]
        assert len(rows) == len(tasks)
        with Path(results_csv).open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=benchmark.EPISODE_FIELDS)
            writer.writeheader()
            writer.writerows(rows)
        return rows

    monkeypatch.setattr(benchmark.runner, "run", fake_run)
    rows = benchmark.rerecord_envs(V1, ["HRISafety/Setup3-v3"], tmp_path / "out")
    assert [r["method"] for r in rows] == [r["method"] for r in shipped_rows]
    for new, old in zip(rows, shipped_rows, strict=True):
        assert not _differences(old, new), new["method"]
        assert new["wall_time_s"] == old["wall_time_s"]
    again, _ = benchmark.load_builtin_episodes(V1)
    assert again == episodes
