"""Training, saving, loading, evaluating SB3 policies (CPU; skipped without Stable-Baselines3)."""

import argparse
import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from hri_safety_gym.evaluation.rollout import rollout
from hri_safety_gym.rl import (
    SHIPPED_POLICY,
    add_train_arguments,
    evaluate_policy,
    load_policy,
    make_eval_env,
    run_train,
    train,
)

ENV = "HRISafety/Setup1-v1"
TINY = {"n_placements": 1, "max_episode_seconds": 1.0}
EVAL = {"human": "stochastic", "n_placements": 2, "max_episode_seconds": 4.0}
"""Evaluation episodes of at most 4 s (200 steps) with a stochastic human, two targets."""


def _acts(policy):
    """The policy acts in rad/s within the bounds, for one observation and a batch."""
    env = make_eval_env(ENV, "none", **TINY)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs, None, np.array([True]), True)
    assert state is None
    assert action.shape == env.action_space.shape
    assert env.action_space.contains(action)
    env.step(action)
    batch, _ = policy.predict(np.stack([obs, obs]), deterministic=True)
    assert batch.shape == (2, *env.action_space.shape)
    env.close()


@pytest.mark.slow
def test_train_command_runs_and_saves_a_model_that_loads_and_acts(tmp_path):
    parser = add_train_arguments(argparse.ArgumentParser())
    args = parser.parse_args(["--algo", "ppo", "--timesteps", "256", "--seed", "3", "--out",
                              str(tmp_path), "--n-envs", "1", "--n-placements", "1",
                              "--episode-seconds", "1", "--checkpoint-freq", "128"])
    assert run_train(args) == 0
    info = json.loads((tmp_path / "training.json").read_text())
    assert info["seed"] == 3 and info["algo"] == "ppo" and info["timesteps"] >= 256
    assert info["command"][:2] == ["hri-safety-gym", "train"]
    assert info["timings"]["steps_per_s"] > 0
    assert {"stable-baselines3", "torch", "hri-safety-gym"} <= set(info["versions"])
    assert list((tmp_path / "checkpoints").glob("model_*_steps.zip"))
    assert list((tmp_path / "logs").glob("progress.csv"))
    _acts(load_policy(tmp_path / "model.zip"))

    again = parser.parse_args(["--timesteps", "128", "--seed", "4", "--out",
                               str(tmp_path / "more"), "--n-envs", "1", "--n-placements", "1",
                               "--episode-seconds", "1", "--init", str(tmp_path / "model.zip")])
    assert run_train(again) == 0
    more = json.loads((tmp_path / "more" / "training.json").read_text())
    assert more["init"]["seed"] == 3
    assert more["timesteps"] == info["timesteps"] + more["run_timesteps"]


@pytest.mark.slow
def test_sac_trains_two_workers_with_a_filter_inside(tmp_path):
    path = train("sac", ENV, "M-4", timesteps=200, seed=1, out_dir=tmp_path, n_envs=2,
                 env_kwargs=TINY, algo_kwargs={"learning_starts": 100, "buffer_size": 1000},
                 verbose=0)
    policy = load_policy(path.parent)
    assert policy.info["filter"] == "M-4" and policy.info["n_envs"] == 2
    assert policy.info["vector"] == "batched"
    _acts(policy)


@pytest.fixture(scope="module")
def shipped():
    return load_policy(SHIPPED_POLICY)


def test_shipped_policy_record_names_its_command_and_seed(shipped):
    info = shipped.info
    assert info["command"][:2] == ["hri-safety-gym", "train"] and "--seed" in info["command"]
    # trained on v0, whose scenes, physics and observations v1 keeps (only info["cost"] differs)
    assert info["env_id"] == ENV.replace("-v1", "-v0") and info["algo"] == "ppo"
    assert SHIPPED_POLICY.stat().st_size < 5_000_000


def test_shipped_policy_does_not_see_the_human(shipped):
    env = make_eval_env(ENV, "none", **TINY)
    obs, _ = env.reset(seed=0)
    env.close()
    layout = env.unwrapped.obs_layout
    moved = obs.copy()
    moved[layout["human_centres"]] += 0.3
    moved[layout["min_distance"]] = 0.0
    np.testing.assert_array_equal(shipped.predict(obs)[0], shipped.predict(moved)[0])


def test_shipped_policy_reaches_targets_without_a_human(shipped):
    rows = evaluate_policy(shipped, ENV, "none", episodes=2, seed=0, human="none",
                           n_placements=2, max_episode_seconds=4.0)
    assert sum(r["placements_done"] for r in rows) >= 1
    assert all(r["contacts"] == 0 for r in rows)


@pytest.mark.parametrize("method", ["none", "M-4", "GVM-SI"])
def test_shipped_policy_under_filters_with_a_stochastic_human(shipped, method):
    rows = evaluate_policy(shipped, ENV, method, episodes=2, seed=10, **EVAL)
    env = make_eval_env(ENV, method, **EVAL)
    info = rollout(env, lambda obs: np.zeros(16, dtype=np.float32), seed=0)[-1]
    env.close()
    assert [set(r) for r in rows] == [set(info["hri_episode"]) | {"episode_return",
                                                                   "episode_cost"}] * 2
    for row in rows:
        assert row["episode_cost"] == row["contacts_robot_caused"]   # info["cost"] per step
        assert 0 <= row["placements_done"] <= EVAL["n_placements"]
        assert row["min_distance_m"] > 0 or row["contacts"] > 0
        if method != "none":
            assert row["contacts_robot_caused"] == 0
