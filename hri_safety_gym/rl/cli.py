"""The ``hri-safety-gym train`` command: :func:`add_train_arguments` and :func:`run_train`."""

from __future__ import annotations

import argparse
import sys

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.rl.envs import NO_HUMAN, TASK_ARM_JOINTS, TRAINING_FILTERS
from hri_safety_gym.rl.train import ALGOS, DEFAULT_SPEED_FRACTION, TRAINING_ENV_DEFAULTS, train


def add_train_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``train`` options to ``parser`` (a subparser); returns it."""
    parser.add_argument("--algo", default="ppo", choices=ALGOS, help="ppo (default) | sac")
    parser.add_argument("--env", default="HRISafety/Setup1-v1",
                        help="env id (default HRISafety/Setup1-v1)")
    parser.add_argument("--filter", default="none", choices=TRAINING_FILTERS,
                        help="safety method inside the training env (default none)")
    parser.add_argument("--timesteps", type=int, default=100_000,
                        help="env steps in total (default 100000)")
    parser.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    parser.add_argument("--out", default="runs/train", help="run folder (default runs/train)")
    parser.add_argument("--n-envs", type=int, default=2, help="parallel workers (default 2)")
    parser.add_argument("--human", default="scripted", choices=("scripted", "stochastic", NO_HUMAN),
                        help="scripted (default) | stochastic | none (the human away)")
    parser.add_argument("--n-placements", type=int,
                        default=TRAINING_ENV_DEFAULTS["n_placements"],
                        help=f"placements per episode (default "
                             f"{TRAINING_ENV_DEFAULTS['n_placements']})")
    parser.add_argument("--episode-seconds", type=float,
                        default=TRAINING_ENV_DEFAULTS["max_episode_seconds"],
                        help=f"episode length limit, s (default "
                             f"{TRAINING_ENV_DEFAULTS['max_episode_seconds']})")
    parser.add_argument("--speed-fraction", type=float, default=DEFAULT_SPEED_FRACTION,
                        help=f"joint speed at action 1, fraction of the limits (default "
                             f"{DEFAULT_SPEED_FRACTION})")
    parser.add_argument("--all-joints", action="store_true",
                        help="drive all 16 joints (default: chest and right arm, 9)")
    parser.add_argument("--hide-human", action="store_true",
                        help="zero the human's observation entries (a human-blind policy)")
    parser.add_argument("--init", default=None,
                        help="continue training this model.zip (its training.json beside it)")
    parser.add_argument("--checkpoint-freq", type=int, default=50_000,
                        help="steps between checkpoints (default 50000)")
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
                 args.n_envs,
                 env_kwargs={"human": args.human, "n_placements": args.n_placements,
                             "max_episode_seconds": args.episode_seconds},
                 speed_fraction=args.speed_fraction,
                 joints=None if args.all_joints else TASK_ARM_JOINTS,
                 hide_human=args.hide_human, init=args.init, checkpoint_freq=args.checkpoint_freq,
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
        else:
            out += [flag, str(value)]
    return out
