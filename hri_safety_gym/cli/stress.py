"""``hri-safety-gym stress``: a stochastic human at high irruption rates; contacts by cause and
ISO/TS 15066 verdicts in ``results.csv`` and ``stress.md``."""

from __future__ import annotations

import argparse

from hri_safety_gym.cli.common import (
    add_robot_arguments,
    expand_envs,
    expand_methods,
    output_folder,
    robot,
)
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation import stress


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``stress``."""
    rates = ",".join(f"{r:g}" for r in stress.STRESS_RATES)
    methods = ",".join(stress.STRESS_METHODS)
    parser.add_argument("--envs", default=None, help="setups (default "
                        + ",".join(e.split("/")[-1].split("-")[0] for e in stress.STRESS_ENVS)
                        + ")")
    parser.add_argument("--rates", default=rates,
                        help=f"irruption rates per minute, comma list (default {rates})")
    parser.add_argument("--methods", default=methods,
                        help=f"method names or package.module:attribute specs (default "
                             f"{methods})")
    add_robot_arguments(parser)
    parser.add_argument("--seeds", type=int, default=stress.STRESS_SEEDS,
                        help=f"episodes per env, rate, method (default {stress.STRESS_SEEDS})")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the first episode (default 0)")
    parser.add_argument("--seconds", type=float, default=stress.STRESS_SECONDS,
                        help=f"simulated seconds per episode (default "
                             f"{stress.STRESS_SECONDS:g})")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--out", default=None,
                        help="output folder (default results/stress-<UTC>)")
    parser.add_argument("--resume", action="store_true",
                        help="skip episodes already in --out (refused if they were run with "
                             "other settings, see its settings.json; default off)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar (default off)")


def run(args: argparse.Namespace) -> int:
    """Run the stress episodes and write the table; returns 0."""
    if args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    try:
        rates = [float(r) for r in args.rates.split(",") if r.strip()]
    except ValueError:
        raise ParameterError(f"--rates must be a comma list of numbers (per minute), got "
                             f"{args.rates!r}") from None
    envs = expand_envs(args.envs) if args.envs else list(stress.STRESS_ENVS)
    methods = expand_methods(args.methods)
    controller, policy = robot(args)
    out = output_folder(args.out, "stress")
    table, report = stress.run_stress(out, envs, rates, methods, args.seeds, args.seed,
                                      args.seconds, args.workers, args.resume,
                                      progress=not args.quiet, controller=controller,
                                      policy=policy)
    episodes = sum(line[-1]["episodes"] for line in table.values())
    failed = sum(line[-1]["failed"] for line in table.values())
    print(f"wrote {out / 'results.csv'} ({episodes} episodes, {failed} failed) and {report}")
    return 0
