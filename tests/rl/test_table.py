"""The safe-RL table's mechanics: planning, the summary maths on fake runs, the labels, the
command's flags, and one tiny end-to-end run (slow). No test asserts a learning outcome."""

import argparse
import csv
import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from hri_safety_gym.envs import SAFE_RL_IDS
from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.rl.cli import add_train_table_arguments, run_train_table
from hri_safety_gym.rl.curves import final_value, learning_curve, moving_average
from hri_safety_gym.rl.policy import SHIPPED_POLICY
from hri_safety_gym.rl.table import (
    AGENTS,
    EVAL_FILE,
    EVAL_SEEDS,
    SEEDS,
    START,
    TableRun,
    TableSettings,
    markdown,
    plan_runs,
    row_label,
    run_summary,
    summarise,
)
from hri_safety_gym.rl.train import INFO_FILE

REACH4 = SAFE_RL_IDS[0]


def test_the_plan_has_a_start_run_then_every_agent_and_seed_per_preset(tmp_path):
    runs = plan_runs(tmp_path)
    assert len(runs) == len(SAFE_RL_IDS) * (1 + len(AGENTS) * len(SEEDS))
    first = runs[0]
    assert (first.agent, first.env_id, first.policy, first.trained) == \
        (START, REACH4, SHIPPED_POLICY, False)
    assert [r.agent for r in runs[:2]] == [START, START]
    trained = runs[2]
    assert trained.out_dir == tmp_path / "SafeReach4-v0" / "PPO" / "seed0"
    assert trained.model == trained.out_dir / "model.zip" and trained.trained
    # seed by seed: every task and agent of seed 0 before seed 1
    per_seed = len(SAFE_RL_IDS) * len(AGENTS)
    assert {r.seed for r in runs[2:2 + per_seed]} == {SEEDS[0]}
    assert {r.env_id for r in runs} == set(SAFE_RL_IDS)
    assert len({r.out_dir for r in runs}) == len(runs)
    assert [r.agent for r in plan_runs(tmp_path, ["PID-Lagrangian"], [REACH4], [5], None)] \
        == ["PID-Lagrangian"]


def test_the_plan_refuses_unknown_agents_tasks_without_a_limit_and_no_seeds(tmp_path):
    with pytest.raises(UnknownNameError):
        plan_runs(tmp_path, ["PPO in GVM-SI"])
    with pytest.raises(ParameterError, match="safe-RL presets"):
        plan_runs(tmp_path, tasks=["HRISafety/Setup1-v3"])
    with pytest.raises(ParameterError, match="seeds"):
        plan_runs(tmp_path, seeds=[])
    with pytest.raises(ParameterError, match="timesteps"):
        TableSettings(0)
    with pytest.raises(ParameterError, match="eval_seeds"):
        TableSettings(10, eval_seeds=())


def _episode(method, seed, ret, cost):
    return {"method": method, "seed": seed, "episode_return": ret, "episode_cost": cost,
            "placements_done": ret / 2, "contacts_robot_caused": cost,
            "iso_exceedance_steps": 0.0, "mean_scale": 1.0 if method == "none" else 0.5}


def test_a_run_summary_is_the_mean_over_its_episodes_and_counts_those_over_the_limit():
    episodes = [_episode("none", 0, 10.0, 0.0), _episode("none", 1, 20.0, 30.0),
                _episode("M-4", 0, 4.0, 0.0)]
    bare = run_summary(episodes, "none", 25.0)
    assert bare["episode_return"] == 15.0 and bare["episode_cost"] == 15.0
    assert bare["over_limit"] == 0.5 and bare["placements_done"] == 7.5
    assert run_summary(episodes, "M-4", 25.0)["mean_scale"] == 0.5
    with pytest.raises(ParameterError, match="GVM-SI"):
        run_summary(episodes, "GVM-SI", 25.0)


def _fake_run(tmp_path, seed, returns, costs, log):
    """A trained run folder: training.json, eval.json and a progress.csv of ``log`` rows."""
    run = TableRun("PPO-Lagrangian", REACH4, seed, tmp_path / f"seed{seed}")
    run.out_dir.mkdir(parents=True)
    (run.out_dir / INFO_FILE).write_text(json.dumps(
        {"timesteps": 1000 + 3 * 1024, "run_timesteps": 3 * 1024,
         "timings": {"train_wall_s": 100.0 + seed}}))
    pairs = enumerate(zip(returns, costs, strict=True))
    episodes = [_episode("none", s, r, c) for s, (r, c) in pairs]
    episodes += [_episode("M-4", s, r / 2, 0.0) for s, r in enumerate(returns)]
    (run.out_dir / EVAL_FILE).write_text(json.dumps({"episodes": episodes}))
    (run.out_dir / "logs").mkdir()
    with (run.out_dir / "logs" / "progress.csv").open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["time/total_timesteps", "hri/episode_return", "hri/episode_cost"])
        for k, (ret, cost) in enumerate(log, 1):
            writer.writerow([1000 + 1024 * k, ret, "" if cost is None else cost])
    return run


def test_the_table_row_is_mean_and_std_over_seeds_of_the_runs_means(tmp_path):
    a = _fake_run(tmp_path, 0, [10.0, 20.0], [0.0, 40.0], [(1.0, 5.0), (2.0, None), (3.0, 7.0)])
    b = _fake_run(tmp_path, 1, [30.0, 30.0], [10.0, 10.0], [(4.0, 1.0), (6.0, 3.0)])
    assert learning_curve(a, "hri/episode_cost") == [(1024, 5.0), (3072, 7.0)]
    assert final_value(a, "hri/episode_return", last=2) == 2.5
    rows = summarise([a, b])
    assert [(r["agent"], r["eval_method"], r["seeds"]) for r in rows] == \
        [("PPO-Lagrangian", "none", 2), ("PPO-Lagrangian", "M-4", 2)]
    bare = rows[0]
    # run means: return 15 and 30, cost 20 and 10, over the limit 0.5 and 0
    assert bare["episode_return"] == 22.5 and bare["episode_return_std"] == 7.5
    assert bare["episode_cost"] == 15.0 and bare["episode_cost_std"] == 5.0
    assert bare["over_limit"] == 0.25 and bare["cost_limit"] == 25.0
    assert bare["train_wall_s"] == 100.5
    assert bare["train_episode_cost"] == np.mean([6.0, 2.0])
    text = markdown(rows)
    assert "| SafeReach4-v0 | PPO-Lagrangian | 25 | 22.5 ± 7.5 | 15.0 ± 5.0 | 0.25 ± 0.25 |" \
        in text
    assert "| SafeReach4-v0 | PPO-Lagrangian behind M-4 | 25 |" in text


def test_the_moving_average_is_trailing_and_shorter_at_the_start():
    assert np.allclose(moving_average([2.0, 4.0, 6.0, 8.0], 2), [2.0, 3.0, 5.0, 7.0])
    assert np.allclose(moving_average([1.0, 3.0], 1), [1.0, 3.0])
    with pytest.raises(ParameterError, match="window"):
        moving_average([1.0], 0)


def test_summarise_needs_every_run_evaluated(tmp_path):
    with pytest.raises(ParameterError, match=EVAL_FILE):
        summarise([TableRun("PPO", REACH4, 0, tmp_path)])


def test_row_labels_name_where_an_agent_was_trained_and_deployed():
    assert row_label("PPO", "none") == "PPO"
    assert row_label("PPO", "M-4") == "PPO behind M-4"
    assert row_label("PPO in M-4", "M-4") == "PPO in M-4"
    assert row_label("PPO in M-4", "none") == "PPO in M-4, bare"
    assert row_label(START, "M-4") == "start behind M-4"


def test_the_command_defaults_to_every_agent_both_presets_and_held_out_seeds():
    args = add_train_table_arguments(argparse.ArgumentParser()).parse_args([])
    assert args.agents == list(AGENTS) and args.tasks == list(SAFE_RL_IDS)
    assert args.eval_seeds == list(EVAL_SEEDS) and not set(args.eval_seeds) & set(args.seeds)
    assert args.init == str(SHIPPED_POLICY) and args.n_envs == 1 and args.jobs == 2
    parsed = add_train_table_arguments(argparse.ArgumentParser()).parse_args(
        ["--agents", "PID-Lagrangian", "--n-envs", "2", "--timesteps", "8", "--eval-seeds", "3"])
    assert (parsed.agents, parsed.n_envs, parsed.timesteps, parsed.eval_seeds) == \
        (["PID-Lagrangian"], 2, 8, [3])


@pytest.mark.slow
def test_train_table_trains_evaluates_summarises_and_resumes(tmp_path):
    args = add_train_table_arguments(argparse.ArgumentParser()).parse_args(
        ["--out", str(tmp_path), "--agents", "PPO-Lagrangian", "--tasks", REACH4,
         "--seeds", "0", "--timesteps", "1", "--jobs", "1", "--eval-seeds", "7"])
    assert run_train_table(args) == 0
    record = json.loads((tmp_path / "table.json").read_text())
    assert [(r["agent"], r["eval_method"]) for r in record["rows"]] == [
        (START, "none"), (START, "M-4"), ("PPO-Lagrangian", "none"), ("PPO-Lagrangian", "M-4")]
    run = tmp_path / "SafeReach4-v0/PPO-Lagrangian/seed0"
    info = json.loads((run / INFO_FILE).read_text())
    assert info["algo"] == "ppo-lag" and info["constrained"]["cost_limit"] == 25.0
    assert info["init"]["path"] == str(SHIPPED_POLICY)
    assert len(info["observation"]["revealed_indices"]) == 139
    episodes = json.loads((run / EVAL_FILE).read_text())["episodes"]
    assert [(e["method"], e["seed"]) for e in episodes] == [("none", 7), ("M-4", 7)]
    assert "| SafeReach4-v0 | PPO-Lagrangian behind M-4 | 25 |" in \
        (tmp_path / "table.md").read_text()
    assert (tmp_path / "curves.png").stat().st_size > 0
    before = (run / "model.zip").stat().st_mtime_ns
    assert run_train_table(args) == 0   # resumed: nothing retrained
    assert (run / "model.zip").stat().st_mtime_ns == before
