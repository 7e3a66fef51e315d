"""The safe-RL baselines: the reward penalty's update, the warm start, stalls and the shipped
robust policy (CPU; skipped without Stable-Baselines3)."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.rl import SHIPPED_POLICY, load_policy, make_eval_env
from hri_safety_gym.rl.lagrangian import dual_step, lagrangian_vec_env, penalised_reward
from hri_safety_gym.rl.policy import ROBUST_POLICY, RLPolicy
from hri_safety_gym.rl.stall import ProgressClock, longest_stall_s, stall_check
from hri_safety_gym.rl.train import reveal_inputs

ENV = "HRISafety/Setup1-v2"


class CostlyEnv(gym.Env):
    """Episodes of 3 steps; reward 1.0 + step index, cost 1 on steps 1 and 2 (2 per episode)."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (1,))

    def reset(self, *, seed=None, options=None):
        self.t = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action):
        self.t += 1
        return (np.zeros(1, dtype=np.float32), 1.0 + self.t, False, self.t == 3,
                {"cost": float(self.t >= 2)})


def test_dual_step_rises_above_the_budget_falls_below_and_stays_non_negative():
    assert dual_step(1.0, 3.0, 0.5, 0.1) == pytest.approx(1.25)
    assert dual_step(1.0, 0.0, 0.5, 0.1) == pytest.approx(0.95)
    assert dual_step(0.02, 0.0, 0.5, 0.1) == 0.0
    assert dual_step(0.0, 0.5, 0.5, 0.1) == 0.0
    assert np.array_equal(penalised_reward([1.0, 2.0], [0.0, 1.0], 0.5), [1.0, 1.5])


def test_the_penalty_wrapper_subtracts_lambda_times_cost_and_updates_lambda_per_episode():
    venv = lagrangian_vec_env(DummyVecEnv([CostlyEnv, CostlyEnv]), budget=0.5, lambda_lr=0.1,
                              lambda_init=0.3)
    venv.reset()
    rewards = []
    for _ in range(3):
        venv.step_async(np.zeros((2, 1)))
        rewards.append(venv.step_wait()[1])
    # steps 1, 2, 3: reward 2, 3, 4, cost 0, 1, 1, lambda 0.3
    assert np.allclose(rewards, [[2.0, 2.0], [3.0 - 0.3, 3.0 - 0.3], [4.0 - 0.3, 4.0 - 0.3]])
    assert venv.finished == [2.0, 2.0]
    assert venv.update_lambda() == 2.0
    assert venv.lam == pytest.approx(0.3 + 0.1 * (2.0 - 0.5))
    assert venv.update_lambda() is None and venv.lam == pytest.approx(0.45)


def _observations(n=40):
    """Observations of a stochastic-human episode under the shipped policy, with the human's
    entries perturbed (the revealed inputs must not matter at the start)."""
    env = make_eval_env(ENV, "none", human="stochastic", n_placements=2,
                        max_episode_seconds=2.0)
    obs = np.array([s.observation for s in steps(env, load_policy(), seed=4, max_steps=n)])
    env.close()
    obs[:, 41:180] += np.random.default_rng(0).normal(0.0, 0.5, (len(obs), 139))
    return obs


def test_the_warm_start_acts_exactly_as_the_shipped_blind_policy():
    shipped = load_policy(SHIPPED_POLICY)
    model = PPO.load(SHIPPED_POLICY, device="cpu")
    reveal_inputs(model, shipped.hidden)
    info = {**shipped.info, "observation": {"hidden_indices": [],
                                            "offset_indices": list(range(41, 180)),
                                            "offset": [0.7] * 139}}
    revealed = RLPolicy(model, info)
    obs = _observations()
    assert np.array_equal(revealed.predict(obs)[0], shipped.predict(obs)[0])
    assert not np.any(model.policy.mlp_extractor.value_net[0].weight[:, 41:180].detach().numpy())
    # without the surgery the human's entries change the actions: the test can fail
    untouched = RLPolicy(PPO.load(SHIPPED_POLICY, device="cpu"), info)
    assert not np.allclose(untouched.predict(obs)[0], shipped.predict(obs)[0])


def test_longest_stall_counts_start_gaps_and_the_tail_to_the_time_limit():
    assert longest_stall_s([1.0, 2.5, 3.0], 3.0) == pytest.approx(1.5)
    assert longest_stall_s([1.0, 2.0], 400.0) == pytest.approx(398.0)
    assert longest_stall_s([], 10.0) == pytest.approx(10.0)

    class Constant:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.zeros(1), state

    clock = ProgressClock(Constant(), index=0, dt=0.5)
    for progress in (0.0, 0.0, 0.5, 0.5, 0.5, 1.0):
        clock.predict(np.array([progress]))
    assert clock.rises_s == [1.0, 2.5]


@pytest.mark.slow
def test_the_shipped_robust_policy_completes_behind_m4_without_stalling():
    """CI-sized: 2 seeds, 30 placements in at most 60 s (the docs: 20 held-out seeds, at most
    400 s). Seed 3 is where the blind ``ppo_setup1`` stalls (27/30, then 35 s without a
    placement in these 60 s): the check can fail."""
    short = {"max_episode_seconds": 60.0}
    rows = stall_check(ROBUST_POLICY, ENV, "M-4", [3, 2000], env_kwargs=short, workers=1)
    assert [r["placements_done"] for r in rows] == [30, 30]
    assert max(r["longest_stall_s"] for r in rows) <= 30.0
    blind = stall_check(SHIPPED_POLICY, ENV, "M-4", [3], env_kwargs=short, workers=1)[0]
    assert blind["placements_done"] < 30 and blind["longest_stall_s"] > 30.0
