"""Falsification: a weakened filter is broken within a small budget, the saved worst
motion replays its failure exactly (also through ``smoke --motions``), the same seed gives the
same search and the same files, and the robustness means what it says."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.cli import expand_envs, main
from hri_safety_gym.cli.falsify import _method_kwargs
from hri_safety_gym.envs import latest_id
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation import falsify
from hri_safety_gym.evaluation.falsify import (
    ROBUSTNESS_CAP,
    ReplayTask,
    RobustnessProbe,
    energy_ratio,
    replay,
    run_falsify,
)
from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.evaluation.smoke import run_motions
from hri_safety_gym.methods import make_method
from hri_safety_gym.safety.iso15066 import transient_contact

TC1_ID = latest_id("TC1")
TC1 = TC1_ID.split("/")[1]
"""TC-1 at its latest version, as the falsify CLI names it."""

WEAK = {"d_min": 0.0, "d_max": 0.05}
"""A deliberately weakened AVM: it restricts only within 5 cm and lets points approach to 0."""
BUDGET = 24
"""Two CMA-ES generations: seed 0 finds the first robot-caused contact at evaluation 11."""


@pytest.fixture(scope="module")
def weak_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("falsify")
    lines, report = run_falsify(out, expand_envs("TC1"), ["M-4"], budget=BUDGET, seed=0,
                                method_kwargs=WEAK, workers=1, gif=True)
    return out, lines, report


@pytest.mark.slow   # the module's search with a GIF, about a minute
def test_a_weakened_avm_is_broken_within_a_small_budget(weak_run):
    out, lines, report = weak_run
    (line,) = lines
    assert line["robot_caused_found"]
    assert line["best_robustness"] < 0.0
    assert line["simulated"] + line["rejected"] == BUDGET
    assert line["reproduced"] is True
    text = report.read_text()
    assert f"| {TC1} | M-4 d_min=0,d_max=0.05 |" in text and "| yes |" in text
    assert (out / "figures" / "convergence.png").exists()
    assert (out / "worst.gif").stat().st_size > 0


@pytest.mark.slow
def test_the_saved_motion_replays_the_failure_exactly(weak_run):
    out, _, _ = weak_run
    entry = json.loads((out / "motions" / f"{TC1}__M-4__worst1.json").read_text())
    assert entry["robustness"] < 0.0 and entry["robot_caused_contacts"] > 0
    path = out / "motions" / entry["motion_file"]
    again = replay(ReplayTask(entry["env"], entry["method"],
                              tuple(entry["method_kwargs"].items()), entry["seed"],
                              entry["seconds"], motion_file=str(path)))
    assert again["robustness"] == entry["robustness"]
    # by hand: the env's own human="replay" with the file, the method, the scripted robot
    env = gym.make(entry["env"], human="replay", motion_file=str(path),
                   max_episode_seconds=entry["seconds"])
    probe = RobustnessProbe(env)
    wrapped = make_method(entry["method"], probe, **entry["method_kwargs"])
    infos = [s.info for s in steps(wrapped, seed=entry["seed"])]
    assert probe.robustness == entry["robustness"]
    assert any(i["hri"]["robot_caused"] for i in infos)
    # the full-strength filter is not broken by it
    strong = replay(ReplayTask(entry["env"], "M-4", (), entry["seed"], entry["seconds"],
                               motion_file=str(path)))
    assert strong["robustness"] >= 0.0 and strong["robot_caused_contacts"] == 0


@pytest.mark.slow
def test_saved_motions_are_regression_tests(weak_run):
    out, _, _ = weak_run
    found = run_motions(out)                        # the method they were found with: fails
    assert not found.passed
    assert all("robot-caused contact" in f for f in found.failures)
    assert len(found.rows) == falsify.N_WORST
    fixed = run_motions(out, method="M-4")          # the full-strength filter: passes
    assert fixed.passed, fixed.failures
    assert main(["smoke", "--motions", str(out)]) == 1
    assert main(["smoke", "--motions", str(out), "--method", "M-4"]) == 0


def test_the_same_seed_gives_the_same_search_and_files(tmp_path):
    kwargs = dict(budget=6, seed=3, method_kwargs=WEAK, workers=1, gif=False, n_worst=2)
    run_falsify(tmp_path / "a", expand_envs("TC1"), ["M-4"], **kwargs)
    run_falsify(tmp_path / "b", expand_envs("TC1"), ["M-4"], **kwargs)
    names = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*")
                   if p.is_file() and p.suffix in (".csv", ".json") and p.name != "summary.json")
    assert "history.csv" in map(str, names) and len(names) == 5
    for name in names:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


@pytest.mark.slow
def test_a_still_robot_is_never_a_failure(weak_run):
    """Whatever the human does (here the motion that broke the weak filter), a robot that
    does not move causes no contact and approaches nothing: robustness at its cap."""
    out, _, _ = weak_run
    entry = json.loads((out / "motions" / f"{TC1}__M-4__worst1.json").read_text())
    row = replay(ReplayTask(entry["env"], "none", (), 0, entry["seconds"],
                            motion_file=str(out / "motions" / entry["motion_file"])),
                 controller=lambda obs: np.zeros(16, dtype=np.float32))
    assert row["status"] == "ok"
    assert row["robot_caused_contacts"] == 0
    assert row["robustness"] == ROBUSTNESS_CAP


def test_an_unfiltered_robot_fails_on_the_envs_own_motion():
    env_id = expand_envs("TC1")[0]
    factory = falsify.MotionFactory(falsify.SearchSpace(env_id))
    text = factory.text(factory.motion(np.zeros(factory.space.size)))
    row = replay(ReplayTask(env_id, "none", (), 0, 4.0, motion_text=text))
    assert row["robot_caused_contacts"] > 0 and row["robustness"] < 0.0


def test_energy_ratio_orders_failures():
    within = transient_contact("lower_arm", 2.0, 0.1).as_dict()
    over = transient_contact("lower_arm", 2.0, 3.0).as_dict()
    face = transient_contact("face", 2.0, 0.01).as_dict()
    assert 0.0 < energy_ratio(within) < 1.0 < energy_ratio(over)
    assert over["exceeded"] and not within["exceeded"]
    assert energy_ratio(face) == falsify.RATIO_CAP


def test_random_search_and_cma_both_run(tmp_path):
    for optimizer in falsify.OPTIMIZERS:
        result = falsify.search(expand_envs("TC1")[0], "M-4", budget=4, seed=1,
                                method_kwargs=WEAK, optimizer=optimizer)
        assert len(result.candidates) == 4
        assert all(math.isfinite(c.robustness) for c in result.candidates)


def test_method_kwargs_parse_and_bad_ones_fail_before_the_search():
    assert _method_kwargs("d_min=0,d_max=0.05, apply=false") == {
        "d_min": 0.0, "d_max": 0.05, "apply": False}
    with pytest.raises(Exception, match="takes no keyword"):
        falsify.search(expand_envs("TC1")[0], "M-4", budget=1, method_kwargs={"bogus": 1.0})


# ---------------------------------------------------------------------- human limits of replays
def _fast_motion(directory, rate: float = 1000.0):
    """The shipped ball-task motion with its frames claimed at ``rate`` (Hz): 20 times its
    speed, beyond the human limits."""
    from hri_safety_gym.envs.human.replay import MOTIONS_DIR, SHIPPED_CSV

    text = (MOTIONS_DIR / SHIPPED_CSV).read_text().replace("# rate_hz = 50",
                                                           f"# rate_hz = {rate:g}")
    path = directory / "fast.csv"
    path.write_text(text)
    return path


@pytest.mark.slow
def test_the_saved_motions_keep_the_human_limits(weak_run):
    out, _, _ = weak_run
    for entry in falsify.saved_motions(out):
        env = gym.make(entry["env"], human="replay", motion_file=entry["path"])
        assert not env.unwrapped.motion.superhuman, entry["path"]


@pytest.mark.parametrize("env_id", [latest_id("TC5"), latest_id("Setup1")])
def test_a_written_motion_replays_exactly_when_falsify_finds_it_within_the_limits(tmp_path,
                                                                               env_id):
    """Falsify's check of a candidate and the replay's check of its file are the same limits
    on the same 50 Hz frames: the file replays when the candidate keeps every limit but the
    table (a scene's, not checked on replays), and is refused otherwise."""
    from hri_safety_gym.envs.human.limits import ROUNDING

    factory = falsify.MotionFactory(falsify.SearchSpace(env_id))
    rng = np.random.default_rng(5)
    verdicts = []
    for k in range(8):
        x = rng.normal(0.0, falsify.SIGMA0 * (1 + k % 4), factory.space.size)
        motion = factory.motion(x)
        _, parts = factory.violation(motion)
        path = factory.write(motion, tmp_path / f"m{k}.csv")
        within = all(v <= ROUNDING for name, v in parts.items() if name != "table")
        try:
            gym.make(env_id, human="replay", motion_file=str(path))
            replayed = True
        except ParameterError as err:
            assert "beyond the human limits" in str(err)
            replayed = False
        assert replayed == within, (k, parts)
        verdicts.append(within)
    assert any(verdicts) and not all(verdicts)


def test_results_rows_say_whether_a_replayed_motion_is_superhuman(tmp_path):
    from hri_safety_gym.evaluation.runner import EpisodeTask, run_episode

    fast = str(_fast_motion(tmp_path))
    short = {"max_episode_seconds": 0.2}
    rows = [run_episode(EpisodeTask(TC1_ID, "none", 0, 0, human=human, env_kwargs=kwargs))
            for human, kwargs in (
                ("replay", {**short, "motion_file": fast, "allow_superhuman": True}),
                ("replay", {**short, "motion_file": "setup1_ball_task.csv"}),
                ("scripted", short),
                ("replay", {**short, "motion_file": fast}))]
    assert [r["superhuman_motion"] for r in rows[:3]] == [1, 0, ""]
    assert [r["status"] for r in rows] == ["ok", "ok", "ok", "failed"]
    assert "beyond the human limits" in rows[3]["error"]


def test_smoke_and_record_refuse_a_superhuman_motion_unless_allowed(tmp_path, capsys):
    motions = tmp_path / "motions"
    motions.mkdir()
    _fast_motion(motions)
    (motions / "fast.json").write_text(json.dumps({
        "motion_file": "fast.csv", "env": TC1_ID, "method": "M-4", "seed": 0, "seconds": 0.3}))
    assert main(["smoke", "--motions", str(motions)]) == 1
    assert "beyond the human limits" in capsys.readouterr().err
    report = tmp_path / "smoke.json"
    main(["smoke", "--motions", str(motions), "--allow-superhuman", "--json", str(report)])
    (row,) = json.loads(report.read_text())["rows"]
    assert (row["status"], row["superhuman_motion"]) == ("ok", 1)
    assert "(superhuman motion)" in capsys.readouterr().out
    gif = str(tmp_path / "fast.gif")
    record = ["record", "TC1", "--motion", str(motions / "fast.csv"), "--seconds", "0.1",
              "--width", "64", "--height", "48", "--out", gif]
    assert main(record) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "beyond the human limits" in err[0]
    assert main([*record, "--allow-superhuman"]) == 0
    assert "warning: superhuman motion: " in capsys.readouterr().err
    assert main(["record", "TC1", "--allow-superhuman", "--out", gif]) == 2
    assert "--allow-superhuman needs --motion" in capsys.readouterr().err
