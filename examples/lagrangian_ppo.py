"""Lagrangian-penalty PPO against plain PPO on ``info["cost"]`` (contact while the robot moves).

Plain PPO maximises the reaching reward r. The Lagrangian variant maximises r - lambda * c, with
c = ``info["cost"]`` (1 on a step with robot-human contact while the command moves the robot),
and after every rollout updates the multiplier by projected gradient ascent on the constraint
E[episode cost] <= cost_limit::

    lambda <- max(0, lambda + lambda_lr * (mean episode cost of the rollout - cost_limit))

Both start from the same weights (the shipped reaching policy by default, so that a few minutes of
training are enough to see the trade-off; ``--from-scratch`` starts from random weights), train
for the same number of steps with a stochastic human that reaches often into the robot's
workspace, and are then evaluated deterministically on the same seeds. The shipped policy was
trained blind to the human (its human entries zeroed); here both variants see the min distance
to the human (:data:`HIDDEN` stays hidden), their first-layer weights on it set to zero first, so
they start as exactly the shipped policy and can learn to use it. Run::

    python examples/lagrangian_ppo.py --timesteps 20000 --episodes 5

It prints the final lambda, and per variant (and for the shipped starting point) the mean
episode cost (contact-while-moving steps), the mean return (reward without the penalty) and the
placements done.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

ENV_ID = "HRISafety/Setup1-v1"
ENV_KWARGS: dict[str, Any] = {"human": "stochastic", "irruption_rate": 30.0,
                              "irruption_margin": 0.0, "n_placements": 30,
                              "max_episode_seconds": 15.0}
"""Setup 1, 30 placements in at most 15 s, with a stochastic human who reaches 30 times a minute
right onto the robot's current target (no margin): contacts happen, so the cost is not zero."""

HIDDEN = ("human_centres", "human_velocities")
"""Observation entries both variants still do not see: they see the min distance (m) only. The
23 world positions and velocities are unnormalised (about 1 m); Adam moves every newly used
first-layer weight by about the learning rate per step, which shifts the features coherently and
wrecked the reaching skill within one rollout in a trial; one scalar does not."""

FINE_TUNE_LR = 1e-4
"""PPO learning rate when starting from the shipped weights (3e-4 from scratch)."""


def make_penalised_vec_env(venv: Any, lam: float, lambda_lr: float, cost_limit: float) -> Any:
    """``venv`` with rewards r - lambda * info["cost"] and lambda updated per rollout."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class LagrangianPenalty(VecEnvWrapper):
        """Subtracts ``lam * info["cost"]`` from every reward and keeps the episode costs."""

        def __init__(self) -> None:
            super().__init__(venv)
            self.lam = lam
            self.running = np.zeros(venv.num_envs)
            self.finished: list[float] = []

        def reset(self) -> np.ndarray:
            self.running[:] = 0.0
            return self.venv.reset()

        def step_wait(self):
            obs, rewards, dones, infos = self.venv.step_wait()
            costs = np.array([info.get("cost", 0.0) for info in infos])
            self.running += costs
            for i in np.flatnonzero(dones):
                self.finished.append(float(self.running[i]))
                self.running[i] = 0.0
            return obs, rewards - self.lam * costs, dones, infos

        def update_lambda(self) -> None:
            """Projected ascent step on lambda from the episodes finished since the last one."""
            if self.finished:
                self.lam = max(0.0, self.lam + lambda_lr * (np.mean(self.finished) - cost_limit))
                self.finished.clear()

    return LagrangianPenalty()


def lambda_callback(penalised: Any) -> Any:
    """A callback that updates lambda at the end of every rollout and logs it."""
    from stable_baselines3.common.callbacks import BaseCallback

    class LambdaUpdate(BaseCallback):
        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            penalised.update_lambda()
            self.logger.record("lagrangian/lambda", penalised.lam)

    return LambdaUpdate()


def evaluate(model: Any, episodes: int, seed: int, speed_fraction: float,
             joints: list[int]) -> dict[str, float]:
    """Mean episode cost, return (without penalty) and placements over ``episodes`` episodes."""
    from hri_safety_gym.rl import make_training_env

    env = make_training_env(ENV_ID, "none", seed, speed_fraction=speed_fraction, joints=joints,
                            hidden=HIDDEN, **ENV_KWARGS)
    costs, returns, placements = [], [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        done, ret, cost = False, 0.0, 0.0
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, info = env.step(action)
            ret, cost, done = ret + reward, cost + info["cost"], terminated or truncated
        costs.append(cost)
        returns.append(ret)
        placements.append(info["hri_episode"]["placements_done"])
    env.close()
    return {"episode_cost": float(np.mean(costs)), "return": float(np.mean(returns)),
            "placements": float(np.mean(placements))}


def reveal_hidden_inputs(model: Any, hidden: np.ndarray) -> None:
    """Zero the first-layer weights of the actor and the critic on the ``hidden`` inputs."""
    import torch

    with torch.no_grad():
        for net in (model.policy.mlp_extractor.policy_net, model.policy.mlp_extractor.value_net):
            net[0].weight[:, torch.as_tensor(hidden)] = 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=20_000, help="steps per variant")
    parser.add_argument("--episodes", type=int, default=5, help="evaluation episodes")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cost-limit", type=float, default=0.0,
                        help="allowed contact-while-moving steps per episode (default 0)")
    parser.add_argument("--lambda-lr", type=float, default=0.02,
                        help="step size of the lambda update (default 0.02)")
    parser.add_argument("--lambda-init", type=float, default=0.0)
    parser.add_argument("--from-scratch", action="store_true",
                        help="random initial weights instead of the shipped policy's")
    args = parser.parse_args()

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from hri_safety_gym.rl import SHIPPED_POLICY, load_policy, make_training_env
    from hri_safety_gym.rl.envs import hidden_indices
    from hri_safety_gym.rl.train import ALGO_DEFAULTS

    torch.set_num_threads(1)
    shipped = load_policy(SHIPPED_POLICY)
    speed_fraction, joints = shipped.speed_fraction, list(shipped.joints)

    def env_fn():
        return make_training_env(ENV_ID, "none", args.seed, speed_fraction=speed_fraction,
                                 joints=joints, hidden=HIDDEN, **ENV_KWARGS)

    probe = env_fn()
    newly_seen = np.setdiff1d(shipped.hidden, hidden_indices(probe.unwrapped.obs_layout, HIDDEN))
    probe.close()
    results, lam = {}, None
    if not args.from_scratch:
        start = time.perf_counter()
        model = PPO.load(SHIPPED_POLICY, device="cpu")
        reveal_hidden_inputs(model, newly_seen)
        results["shipped"] = evaluate(model, args.episodes, 1000 + args.seed, speed_fraction,
                                      joints)
        results["shipped"]["train_s"] = 0.0
    for variant in ("ppo", "lagrangian"):
        start = time.perf_counter()
        venv = make_vec_env(env_fn, n_envs=2, seed=args.seed)
        penalised = None
        if variant == "lagrangian":
            venv = penalised = make_penalised_vec_env(venv, args.lambda_init, args.lambda_lr,
                                                      args.cost_limit)
        if args.from_scratch:
            model = PPO("MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0,
                        **ALGO_DEFAULTS["ppo"])
        else:
            model = PPO.load(SHIPPED_POLICY, env=venv, device="cpu", seed=args.seed, verbose=0,
                             custom_objects={"learning_rate": FINE_TUNE_LR})
            reveal_hidden_inputs(model, newly_seen)
        model.learn(args.timesteps,
                    callback=lambda_callback(penalised) if penalised is not None else None)
        if penalised is not None:
            lam = penalised.lam
        venv.close()
        results[variant] = evaluate(model, args.episodes, 1000 + args.seed, speed_fraction,
                                    joints)
        results[variant]["train_s"] = time.perf_counter() - start

    print(f"final lambda: {lam:.4f} (cost limit {args.cost_limit} per episode)")
    print(f"{'variant':<11} {'episode cost':>12} {'return':>8} {'placements':>10} "
          f"{'train s':>8}")
    for variant, r in results.items():
        print(f"{variant:<11} {r['episode_cost']:>12.2f} {r['return']:>8.2f} "
              f"{r['placements']:>10.2f} {r['train_s']:>8.0f}")


if __name__ == "__main__":
    main()
