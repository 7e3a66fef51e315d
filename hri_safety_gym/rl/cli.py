"""The ``hri-safety-gym train`` command: :func:`add_train_arguments` and :func:`run_train`."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from hri_safety_gym.envs import latest_id
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.rl.envs import NO_HUMAN, TASK_ARM_JOINTS
from hri_safety_gym.rl.lagrangian import LAMBDA_LR, PID_GAINS
from hri_safety_gym.rl.train import (
    ALGOS,
    DEFAULT_SPEED_FRACTION,
    TRAINING_ENV_DEFAULTS,
    VECTOR_KINDS,
    resolve_cost_limit,
    train,
)


def parse_env_kwargs(text: str | None) -> dict[str, Any]:
    """``"irruption_rate=30,cost=ssm,info=light"`` -> a dict: each value an int, a float,
    ``True``/``False`` (``true``/``false``) or else the string.

    Raises:
        ParameterError: an item that is not ``name=value``, or a name given twice.
    """
    out: dict[str, Any] = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        name, sep, raw = (part.strip() for part in item.partition("="))
        if not sep or not name.isidentifier():
            raise ParameterError(f"--env-kwargs items must be name=value, got {item.strip()!r}")
        if name in out:
            raise ParameterError(f"--env-kwargs gives {name} twice")
        out[name] = _value(raw)
    return out


def _value(raw: str) -> Any:
    """A command-line value as an int, float, bool or str."""
    if raw.lower() in ("true", "false"):
        return raw.lower() == "true"
    for kind in (int, float):
        try:
            return kind(raw)
        except ValueError:
            pass
    return raw


def env_kwargs_of(args: argparse.Namespace) -> dict[str, Any]:
    """The env keywords of parsed ``train`` arguments: ``--env-kwargs`` and the flags
    ``--human``, ``--n-placements``, ``--episode-seconds`` (``max_episode_seconds``).

    Raises:
        ParameterError: a keyword given both ways.
    """
    kwargs = parse_env_kwargs(args.env_kwargs)
    for flag, name, value in (("--human", "human", args.human),
                              ("--n-placements", "n_placements", args.n_placements),
                              ("--episode-seconds", "max_episode_seconds",
                               args.episode_seconds)):
        if value is None:
            continue
        if name in kwargs:
            raise ParameterError(f"{name} is given by {flag} and by --env-kwargs")
        kwargs[name] = value
    return kwargs


def add_train_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``train`` options to ``parser`` (a subparser); returns it."""
    parser.add_argument("--algo", default="ppo", choices=ALGOS,
                        help="ppo (default) | sac | ppo-lag (PPO-Lagrangian, cost critic) | "
                             "ppo-pid (PID-Lagrangian, cost critic)")
    parser.add_argument("--env", default=latest_id("Setup1"),
                        help="env id, e.g. a safe-RL preset HRISafety/SafeReach4-v0 (default "
                             "%(default)s)")
    parser.add_argument("--env-kwargs", default=None,
                        help="env keywords as name=value,... (ints, floats, true/false, "
                             "strings), e.g. irruption_rate=30,cost=ssm (default none)")
    parser.add_argument("--filter", default="none",
                        help="safety method inside the training env: a method name or "
                             "package.module:attribute (default none)")
    parser.add_argument("--timesteps", type=int, default=100_000,
                        help="env steps in total (default 100000)")
    parser.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    parser.add_argument("--out", default="runs/train", help="run folder (default runs/train)")
    parser.add_argument("--n-envs", type=int, default=2, help="parallel envs (default 2)")
    parser.add_argument("--vector", default="batched", choices=VECTOR_KINDS,
                        help="with --n-envs > 1: batched (default; the envs over at most one "
                             "worker process per CPU) | subproc (one SubprocVecEnv process "
                             "per env)")
    parser.add_argument("--human", default=None, choices=("scripted", "stochastic", NO_HUMAN),
                        help="scripted | stochastic | none (the human away) (default: the "
                             "env's: scripted in the setups, stochastic in the presets)")
    parser.add_argument("--n-placements", type=int, default=None,
                        help=f"placements per episode (default "
                             f"{TRAINING_ENV_DEFAULTS['n_placements']}, a preset's own)")
    parser.add_argument("--episode-seconds", type=float, default=None,
                        help=f"episode length limit, s (default "
                             f"{TRAINING_ENV_DEFAULTS['max_episode_seconds']}, a preset's "
                             f"own)")
    parser.add_argument("--speed-fraction", type=float, default=DEFAULT_SPEED_FRACTION,
                        help=f"joint speed at action 1, fraction of the limits (default "
                             f"{DEFAULT_SPEED_FRACTION})")
    parser.add_argument("--all-joints", action="store_true",
                        help="drive all 16 joints (default: chest and right arm, 9)")
    parser.add_argument("--hide-human", action="store_true",
                        help="zero the human's observation entries (a human-blind policy; "
                             "default off)")
    parser.add_argument("--init", default=None,
                        help="continue training this model.zip (its training.json beside it; "
                             "default: a new model)")
    parser.add_argument("--checkpoint-freq", type=int, default=50_000,
                        help="steps between checkpoints (default 50000)")
    parser.add_argument("--learning-rate", type=float, default=None,
                        help="override the learning rate (also of --init's model; default: "
                             "the algorithm's, or --init's)")
    parser.add_argument("--cost-limit", type=float, default=None,
                        help="ppo-lag, ppo-pid: allowed mean episode cost (sum of "
                             "info['cost']; default: the preset's, needed on other ids)")
    parser.add_argument("--pid-gains", type=float, nargs=3, default=list(PID_GAINS),
                        metavar=("KP", "KI", "KD"),
                        help=f"ppo-pid: the PID gains on lambda (default "
                             f"{' '.join(map(str, PID_GAINS))})")
    parser.add_argument("--cost-budget", type=float, default=None,
                        help="ppo, sac: the Lagrangian reward penalty r - lambda c (no cost "
                             "critic) with this mean episode cost allowed; default: reward "
                             "only")
    parser.add_argument("--lambda-lr", type=float, default=LAMBDA_LR,
                        help=f"step of the Lagrange multiplier per rollout, with ppo-lag and "
                             f"--cost-budget (default {LAMBDA_LR})")
    return parser


def run_train(args: argparse.Namespace) -> int:
    """Run ``train`` from parsed arguments; returns the exit code (2 without the ``rl`` extra).

    Raises:
        ParameterError, UnknownNameError: bad values (the CLI prints them).
    """
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        print("hri-safety-gym: train needs the rl extra: pip install 'hri-safety-gym[rl]'",
              file=sys.stderr)
        return 2

    if args.timesteps < 1:
        raise ParameterError(f"--timesteps must be >= 1, got {args.timesteps}")
    path = train(args.algo, args.env, args.filter, args.timesteps, args.seed, args.out,
                 args.n_envs, env_kwargs=env_kwargs_of(args),
                 speed_fraction=args.speed_fraction,
                 joints=None if args.all_joints else TASK_ARM_JOINTS,
                 hide_human=args.hide_human, init=args.init, checkpoint_freq=args.checkpoint_freq,
                 learning_rate=args.learning_rate, cost_budget=args.cost_budget,
                 lambda_lr=args.lambda_lr, cost_limit=args.cost_limit,
                 pid_gains=args.pid_gains, vector=args.vector,
                 command=["hri-safety-gym", "train", *_argv(args)])
    print(f"wrote {path}")
    return 0


def _argv(args: argparse.Namespace) -> list[str]:
    """The options of ``args`` as a command line (for the run record)."""
    out = []
    for key, value in vars(args).items():
        if key in ("command", "func"):
            continue
        flag = "--" + key.replace("_", "-")
        if isinstance(value, bool):
            out += [flag] if value else []
        elif value is None:
            continue
        elif isinstance(value, list):
            out += [flag, *map(str, value)]
        else:
            out += [flag, str(value)]
    return out


def add_train_table_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``train-table`` options to ``parser`` (a subparser); returns it."""
    from hri_safety_gym.rl import table
    from hri_safety_gym.rl.policy import SHIPPED_POLICY

    parser.add_argument("--out", default="runs/table", help="table folder (default runs/table)")
    parser.add_argument("--agents", nargs="+", default=list(table.AGENTS),
                        choices=list(table.AGENTS),
                        help=f"agents (default all: {', '.join(table.AGENTS)})")
    parser.add_argument("--tasks", nargs="+", default=list(table.TASKS),
                        help=f"safe-RL preset ids (default {' '.join(table.TASKS)})")
    parser.add_argument("--seeds", nargs="+", type=int, default=list(table.SEEDS),
                        help="training seeds (default 0 1 2)")
    parser.add_argument("--timesteps", type=int, default=table.TIMESTEPS,
                        help=f"env steps per run (default {table.TIMESTEPS})")
    parser.add_argument("--n-envs", type=int, default=1,
                        help="envs per run (> 1: the batched vector env; default 1)")
    parser.add_argument("--jobs", type=int, default=2,
                        help="runs trained and evaluated at a time, one process each "
                             "(default 2)")
    parser.add_argument("--init", default=str(SHIPPED_POLICY),
                        help="the initial policy, DIR/model.zip (default the shipped "
                             "ppo_setup1)")
    parser.add_argument("--learning-rate", type=float, default=table.FINE_TUNE_LR,
                        help=f"fine-tuning learning rate (default {table.FINE_TUNE_LR})")
    parser.add_argument("--eval-seeds", nargs="+", type=int, default=list(table.EVAL_SEEDS),
                        help=f"held-out evaluation seeds, one episode each, bare and behind "
                             f"M-4 (default {table.EVAL_SEEDS[0]}..{table.EVAL_SEEDS[-1]})")
    parser.add_argument("--figure", default=None,
                        help="learning-curve PNG (default OUT/curves.png)")
    return parser


def run_train_table(args: argparse.Namespace) -> int:
    """Train and evaluate (skipping finished runs) and summarise the safe-RL table:
    ``OUT/table.md``, ``OUT/table.json``, the learning curves; returns the exit code."""
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        print("hri-safety-gym: train-table needs the rl extra: pip install 'hri-safety-gym[rl]'",
              file=sys.stderr)
        return 2
    import json
    from pathlib import Path

    from hri_safety_gym.rl import table
    from hri_safety_gym.rl.curves import plot_curves

    settings = table.TableSettings(args.timesteps, args.n_envs, args.learning_rate,
                                   Path(args.init), tuple(args.eval_seeds))
    out = Path(args.out)
    runs = table.plan_runs(out, args.agents, args.tasks, args.seeds, start=settings.init)
    command = ["hri-safety-gym", "train-table", *_argv(args)]
    wall = table.complete_all(runs, settings, args.jobs, command)
    print(f"trained and evaluated {len(runs)} runs in {wall:.0f} s (this invocation)")
    rows = table.summarise(runs)
    (out / "table.md").write_text(table.markdown(rows))
    trained = [r for r in rows if r["eval_method"] == "none" and r["agent"] != table.START]
    record = {"command": command, "timesteps_per_run": args.timesteps,
              "n_envs": args.n_envs, "seeds": args.seeds, "eval_seeds": args.eval_seeds,
              "runs": len(runs), "wall_s_this_invocation": round(wall, 1),
              "train_wall_s_sum_of_runs": round(sum(r["train_wall_s"] * r["seeds"]
                                                    for r in trained), 1),
              "rows": rows}
    (out / "table.json").write_text(json.dumps(record, indent=2) + "\n")
    limits = {t: resolve_cost_limit(t, {}, None) for t in args.tasks}
    figure = plot_curves([r for r in runs if r.trained], args.figure or out / "curves.png",
                         limits)
    print(table.markdown(rows))
    print(f"wrote {out / 'table.md'}, {out / 'table.json'}, {figure}")
    return 0
