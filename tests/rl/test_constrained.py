"""The cost-critic PPOs (PPO-Lagrangian, PID-Lagrangian) and their multipliers: mechanics on
short runs (CPU; skipped without Stable-Baselines3). No test asserts a learning outcome."""

import argparse
import csv
import json

import gymnasium as gym
import numpy as np
import pytest

from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.rl.lagrangian import DualAscent, PIDLagrangian
from tests.imports import imported_after
from tests.reference.literal_gae import literal_gae

sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from hri_safety_gym.rl import load_policy  # noqa: E402
from hri_safety_gym.rl.cli import (  # noqa: E402
    add_train_arguments,
    env_kwargs_of,
    parse_env_kwargs,
    run_train,
)
from hri_safety_gym.rl.constrained import (  # noqa: E402
    ConstrainedPPO,
    CostRolloutBuffer,
    combined_advantage,
    gae,
)
from hri_safety_gym.rl.envs import check_env_kwargs  # noqa: E402
from hri_safety_gym.rl.train import make_multiplier, resolve_cost_limit  # noqa: E402

PRESET = "HRISafety/SafeReach4-v0"


class CostlyEnv(gym.Env):
    """Episodes of 3 steps, truncated; observation the step index / 3, reward 1, cost 1 on
    steps 2 and 3 (2 per episode)."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (1,))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action):
        self.t += 1
        return (np.full(1, self.t / 3, dtype=np.float32), 1.0, False, self.t == 3,
                {"cost": float(self.t >= 2)})


def _model(multiplier=None, n_steps=7, **kwargs):
    env = DummyVecEnv([CostlyEnv, CostlyEnv])
    return ConstrainedPPO("MlpPolicy", env, cost_limit=0.5, n_steps=n_steps, batch_size=7,
                          n_epochs=2, seed=0, device="cpu",
                          multiplier=multiplier or DualAscent(lr=0.1), **kwargs)


def _one_rollout(model):
    _, callback = model._setup_learn(total_timesteps=model.n_steps * 2, callback=None)
    callback.init_callback(model)
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    return model.rollout_buffer


def test_dual_ascent_rises_above_the_limit_falls_below_and_clips_at_zero():
    lam = DualAscent(lr=0.1, value=0.3)
    assert lam.update(2.0, 0.5) == pytest.approx(0.45)
    assert lam.update(0.0, 0.5) == pytest.approx(0.40)
    assert lam.update(0.0, 10.0) == 0.0 and lam.value == 0.0
    with pytest.raises(ParameterError, match="lr"):
        DualAscent(lr=0.0)


def test_pid_lagrangian_terms_by_hand():
    pid = PIDLagrangian(kp=0.5, ki=0.1, kd=0.2)
    # error 3: I = 3, no derivative on the first update
    assert pid.update(8.0, 5.0) == pytest.approx(0.5 * 3 + 0.1 * 3)
    # error 5: I = 8, cost rose by 2
    assert pid.update(10.0, 5.0) == pytest.approx(0.5 * 5 + 0.1 * 8 + 0.2 * 2)
    # error -4: I = 4, cost fell (derivative 0): 0.5 * -4 + 0.1 * 4 < 0 -> 0
    assert pid.update(1.0, 5.0) == 0.0 and pid.integral == pytest.approx(4.0)
    # error -5: I clips at 0
    pid.update(0.0, 5.0)
    assert pid.integral == 0.0 and pid.value == 0.0
    smooth = PIDLagrangian(kp=1.0, ki=0.0, kd=0.0, ema_p=0.5)
    smooth.update(4.0, 0.0)
    assert smooth.update(0.0, 0.0) == pytest.approx(2.0)   # 0.5 * 4 + 0.5 * 0
    with pytest.raises(ParameterError, match="ema_p"):
        PIDLagrangian(ema_p=1.0)


def test_gae_agrees_with_the_literal_definition():
    rng = np.random.default_rng(0)
    rewards, values = rng.normal(size=(9, 3)), rng.normal(size=(9, 3))
    starts = (rng.random((9, 3)) < 0.3).astype(np.float32)
    last, dones = rng.normal(size=3), np.array([True, False, True])
    assert np.allclose(gae(rewards, values, starts, last, dones, 0.97, 0.9),
                       literal_gae(rewards, values, starts, last, dones, 0.97, 0.9), atol=1e-5)


def test_the_buffer_holds_the_costs_and_cost_advantages_by_gae():
    model = _model()
    buffer = _one_rollout(model)
    assert isinstance(buffer, CostRolloutBuffer)
    raw = np.tile([[0.0], [1.0], [1.0]], (3, 2))[:7]
    truncated = np.tile([[False], [False], [True]], (3, 2))[:7]
    # a truncated step's cost is bootstrapped with V_c of the last observation, as SB3 does
    bootstrap = model.gamma * model.cost_value(np.ones((1, 1)))[0]
    assert np.allclose(buffer.costs, raw + truncated * bootstrap, atol=1e-6)
    observed = np.tile([[0.0], [1 / 3], [2 / 3]], (3, 2))[:7]
    assert np.allclose(buffer.cost_values,
                       model.cost_value(observed.reshape(-1, 1)).reshape(7, 2), atol=1e-6)
    expected = literal_gae(buffer.costs, buffer.cost_values, buffer.episode_starts,
                           model.cost_value(model._last_obs), model._last_episode_starts,
                           model.gamma, model.gae_lambda)
    assert np.allclose(buffer.cost_advantages, expected, atol=1e-5)
    assert np.allclose(buffer.cost_returns, buffer.cost_advantages + buffer.cost_values)
    # two episodes per env finished, each costing 2: lambda = 0 + 0.1 * (2 - 0.5)
    assert model.multiplier.value == pytest.approx(0.15)


def test_the_policy_is_trained_on_the_combined_advantage_and_the_cost_critic_on_costs():
    a_r, a_c = np.array([1.0, -1.0, 3.0]), np.array([2.0, 0.0, 1.0])
    assert np.allclose(combined_advantage(a_r, a_c, 0.5, False), (a_r - 0.5 * a_c) / 1.5)
    z = (a_r - a_r.mean()) / (a_r.std() + 1e-8)
    assert np.allclose(combined_advantage(a_r, a_c, 2.0, True), (z - 2.0 * (a_c - 1.0)) / 3.0)

    model = _model()
    buffer = _one_rollout(model)
    a_r, a_c = buffer.advantages.copy(), buffer.cost_advantages.copy()
    before = [p.detach().clone() for p in model.cost_critic.parameters()]
    model.train()
    flat = combined_advantage(a_r, a_c, model.multiplier.value, True)
    assert np.allclose(buffer.advantages, buffer.swap_and_flatten(flat))
    after = list(model.cost_critic.parameters())
    assert any(not np.allclose(b, p.detach()) for b, p in zip(before, after, strict=True))
    assert model.logger.name_to_value["train/cost_value_loss"] > 0


def test_a_saved_model_keeps_its_cost_critic_and_multiplier(tmp_path):
    model = _model(multiplier=PIDLagrangian(kp=0.2))
    _one_rollout(model)
    model.save(tmp_path / "m.zip")
    again = ConstrainedPPO.load(tmp_path / "m.zip", device="cpu")
    obs = np.array([[0.1], [0.7]])
    assert np.allclose(again.cost_value(obs), model.cost_value(obs))
    assert again.multiplier == model.multiplier and again.cost_limit == 0.5


def test_multipliers_and_limits_of_the_train_command():
    assert isinstance(make_multiplier("ppo-lag", 0.2), DualAscent)
    pid = make_multiplier("ppo-pid", pid_gains=(1.0, 2.0, 3.0))
    assert (pid.kp, pid.ki, pid.kd) == (1.0, 2.0, 3.0)
    assert resolve_cost_limit(PRESET, {}, None) == 25.0
    assert resolve_cost_limit(PRESET, {"cost": "ssm"}, None) == 150.0
    assert resolve_cost_limit("HRISafety/Setup1-v3", {}, 3.0) == 3.0
    with pytest.raises(ParameterError, match="cost_limit"):
        resolve_cost_limit("HRISafety/Setup1-v3", {}, None)


def test_env_kwargs_are_parsed_and_checked():
    assert parse_env_kwargs("irruption_rate=30, max_episode_seconds=20.5,cost=ssm,"
                            "servo_anti_windup=false") == {
        "irruption_rate": 30, "max_episode_seconds": 20.5, "cost": "ssm",
        "servo_anti_windup": False}
    assert parse_env_kwargs(None) == {}
    with pytest.raises(ParameterError, match="name=value"):
        parse_env_kwargs("irruption_rate")
    with pytest.raises(ParameterError, match="twice"):
        parse_env_kwargs("cost=ssm,cost=contact")
    check_env_kwargs(PRESET, {"irruption_rate": 30, "cost": "ssm", "sensor": "depth"})
    check_env_kwargs("HRISafety/Setup1-v3", {"irruption_rate": 30, "n_placements": 3})
    check_env_kwargs(PRESET, {"n_placements": 30, "max_episode_steps": 4500})
    with pytest.raises(UnknownNameError, match=r"'irruptions'.*irruption_rate"):
        check_env_kwargs(PRESET, {"irruptions": 30})
    parser = add_train_arguments(argparse.ArgumentParser())
    args = parser.parse_args(["--env-kwargs", "max_episode_seconds=3", "--episode-seconds", "4"])
    with pytest.raises(ParameterError, match="--episode-seconds and by --env-kwargs"):
        env_kwargs_of(args)
    args = parser.parse_args(["--env-kwargs", "irruption_rate=5", "--human", "stochastic"])
    assert env_kwargs_of(args) == {"irruption_rate": 5, "human": "stochastic"}


def test_the_constrained_module_is_loaded_only_when_used():
    assert imported_after("import hri_safety_gym.rl", ("torch", "stable_baselines3")) == []


@pytest.mark.slow
def test_train_ppo_lag_runs_end_to_end_on_a_preset(tmp_path):
    parser = add_train_arguments(argparse.ArgumentParser())
    args = parser.parse_args(["--algo", "ppo-lag", "--env", PRESET, "--timesteps", "256",
                              "--n-envs", "1", "--out", str(tmp_path),
                              "--env-kwargs", "max_episode_seconds=15"])
    assert run_train(args) == 0
    info = json.loads((tmp_path / "training.json").read_text())
    assert info["algo"] == "ppo-lag" and info["env_kwargs"] == {"max_episode_seconds": 15}
    assert info["constrained"]["cost_limit"] == 25.0
    assert info["constrained"]["multiplier"] == "DualAscent"
    with open(tmp_path / "logs" / "progress.csv") as f:
        header = next(csv.reader(f))
    assert {"lagrangian/lambda", "lagrangian/episode_cost", "lagrangian/cost_limit"} <= set(header)
    policy = load_policy(tmp_path)
    env = gym.make(PRESET)
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs, deterministic=True)
    assert env.action_space.contains(action)
    env.close()


@pytest.mark.slow
def test_ppo_pid_trains_on_the_batched_vector_env(tmp_path):
    from hri_safety_gym.rl.train import train

    path = train("ppo-pid", PRESET, timesteps=128, out_dir=tmp_path, n_envs=2,
                 env_kwargs={"max_episode_seconds": 1.0},
                 algo_kwargs={"n_steps": 64, "batch_size": 64, "n_epochs": 1}, verbose=0)
    info = json.loads((path.parent / "training.json").read_text())
    assert info["vector"] == "batched" and info["constrained"]["multiplier"] == "PIDLagrangian"
    with open(tmp_path / "logs" / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert rows and all(float(r["lagrangian/episode_cost"]) >= 0 for r in rows
                        if r["lagrangian/episode_cost"])


@pytest.mark.slow
def test_ppo_algorithms_start_from_each_others_models_and_continue(tmp_path):
    from stable_baselines3 import PPO

    from hri_safety_gym.rl import SHIPPED_POLICY
    from hri_safety_gym.rl.train import train

    kwargs = {"env_kwargs": {"max_episode_seconds": 1.0}, "n_envs": 1, "verbose": 0,
              "hide_human": True}
    first = train("ppo-lag", PRESET, timesteps=64, out_dir=tmp_path / "a",
                  init=SHIPPED_POLICY, **kwargs)
    shipped = PPO.load(SHIPPED_POLICY, device="cpu")
    start = ConstrainedPPO.load(first, device="cpu")
    info = json.loads((tmp_path / "a" / "training.json").read_text())
    assert info["init"]["algo"] == "ppo" and info["timesteps"] > shipped.num_timesteps
    # one rollout's update (40 Adam steps of at most about the learning rate) from the shipped
    # weights, not from a new initialisation
    change = (start.policy.action_net.weight - shipped.policy.action_net.weight).abs().max()
    assert float(change) < 0.05
    second = train("ppo-lag", PRESET, timesteps=64, out_dir=tmp_path / "b", init=first,
                   cost_limit=3.0, **kwargs)
    more = json.loads((second.parent / "training.json").read_text())
    assert more["init"]["algo"] == "ppo-lag" and more["constrained"]["cost_limit"] == 3.0
    with pytest.raises(ParameterError, match="trained with ppo-lag"):
        train("sac", PRESET, timesteps=64, out_dir=tmp_path / "c", init=first, **kwargs)
    # the other PPO algorithms start from the constrained model's networks, lambda from 0
    lagrangian = ConstrainedPPO.load(second, device="cpu")
    pid = ConstrainedPPO.load(train("ppo-pid", PRESET, timesteps=64, out_dir=tmp_path / "d",
                                    init=second, **kwargs), device="cpu")
    plain = PPO.load(train("ppo", PRESET, timesteps=64, out_dir=tmp_path / "e", init=second,
                           **kwargs), device="cpu")
    for model in (pid, plain):
        change = (model.policy.action_net.weight - lagrangian.policy.action_net.weight)
        assert float(change.abs().max()) < 0.05
    cost_change = pid.cost_critic[0].weight - lagrangian.cost_critic[0].weight
    assert float(cost_change.abs().max()) < 0.05
    pid_info = json.loads((tmp_path / "d" / "training.json").read_text())
    assert pid_info["init"]["algo"] == "ppo-lag"
    assert pid_info["constrained"]["multiplier"] == "PIDLagrangian"


def test_the_shipped_lagrangian_policy_is_a_constrained_model_that_sees_the_human():
    """``ppo_lag_safereach6``: PPO-Lagrangian with its cost critic, recorded with its command,
    seed and initial policy (a path in the repo), and acting on the human's entries."""
    from hri_safety_gym.rl import LAGRANGIAN_REACH6_POLICY, SHIPPED_POLICY
    from hri_safety_gym.rl.envs import make_eval_env

    policy = load_policy(LAGRANGIAN_REACH6_POLICY)
    info = policy.info
    assert isinstance(policy.model, ConstrainedPPO) and info["algo"] == "ppo-lag"
    assert info["env_id"] == "HRISafety/SafeReach6-v0" and info["seed"] == 1
    assert info["command"][:2] == ["hri-safety-gym", "train-table"]
    init = info["command"][info["command"].index("--init") + 1]
    assert (SHIPPED_POLICY.parents[4] / init).resolve() == SHIPPED_POLICY.resolve()
    assert info["constrained"]["cost_limit"] == 25.0 and not info["observation"]["hidden"]
    env = make_eval_env("HRISafety/SafeReach6-v0", "none")
    obs, _ = env.reset(seed=0)
    env.close()
    moved = obs.copy()
    moved[env.unwrapped.obs_layout["min_distance"]] = 0.0
    assert not np.array_equal(policy.predict(obs)[0], policy.predict(moved)[0])
