"""``hri-safety-gym evaluate``: run every (env, method, episode) and write ``results.csv``, the
per-step traces of the test cases in ``steps/``, the figures and ``report.md`` into a results
folder."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from hri_safety_gym.cli.common import (
    BACKENDS,
    add_robot_arguments,
    draw_figures,
    expand_envs,
    expand_methods,
    number,
    output_folder,
    phase,
    robot,
    silent,
)
from hri_safety_gym.envs import SETUP_IDS, latest_id
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.safety.perception import SENSORS

QUICK_ENVS = "Setup1,Setup2,Setup6,TC1-6"
"""The default evaluation: three setups with much interaction, and every test case."""

DEFAULT_METHODS = "none,M-1,M-2,M-3,M-4,GVM-SI,M-4+Withdrawal"
"""The dissertation's comparison (section 3.3.3 and 4.3) plus Withdrawal."""

FULL_EPISODES = 10
"""Episodes per setup and method of ``--full`` (the dissertation's protocol, section 3.4.1)."""

EVALUATE_HUMANS = ("scripted", "stochastic")
"""``--human`` of ``evaluate``: the env's ``human=`` kinds that need no recording (the test cases'
humans are scripted whatever it says)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``evaluate``."""
    parser.add_argument("--envs", default=None,
                        help=f"ids or ranges, e.g. Setup1-8,TC1-6 (default {QUICK_ENVS}; "
                             "Setup1-8 with --full)")
    parser.add_argument("--methods", default=DEFAULT_METHODS,
                        help=f"method names or package.module:attribute specs (default "
                             f"{DEFAULT_METHODS})")
    parser.add_argument("--episodes", type=number(int, 1, strict=False), default=None,
                        help=f"episodes per env and method (default 1; {FULL_EPISODES} with "
                             f"--full)")
    parser.add_argument("--full", action="store_true",
                        help="the dissertation's protocol: setups 1..8, 10 episodes per method "
                             "(default off)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the first episode (default 0)")
    parser.add_argument("--human", default="scripted", choices=EVALUATE_HUMANS,
                        help="scripted | stochastic (default scripted)")
    parser.add_argument("--sensor", default="suit", choices=SENSORS,
                        help="suit | depth (default suit)")
    parser.add_argument("--workers", type=number(int, 1, strict=False), default=None,
                        help="processes (default: CPU count)")
    parser.add_argument("--backend", default="local", choices=BACKENDS,
                        help="local | ray (default local)")
    parser.add_argument("--address", default=None,
                        help="Ray cluster address (default: local Ray)")
    add_robot_arguments(parser)
    parser.add_argument("--si-params", default=None,
                        help="GVM-SI parameters from 'calibrate-fair' (default: the shipped fair "
                             "fit, hri_safety_gym/data/si_params_fair.json)")
    parser.add_argument("--out", default=None,
                        help="output folder (default results/<UTC time>)")
    parser.add_argument("--resume", action="store_true",
                        help="skip episodes already in --out (refused if they were run with "
                             "other settings, see its settings.json; default off)")
    parser.add_argument("--no-fast-forward", action="store_true",
                        help="step stalled periodic episodes to the time limit instead of "
                             "repeating their last period (same metrics, slower; default off)")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress bar and no phase lines on stderr (default off)")


def run(args: argparse.Namespace) -> int:
    """Run the episodes, then write the figures and the report; returns the exit code."""
    from hri_safety_gym.evaluation import runner
    from hri_safety_gym.evaluation.report import write_report

    if args.episodes is not None and args.episodes < 1:
        raise ParameterError(f"--episodes must be >= 1, got {args.episodes}")
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    envs = args.envs or (",".join(SETUP_IDS) if args.full else QUICK_ENVS)
    episodes = args.episodes or (FULL_EPISODES if args.full else 1)
    env_ids, methods = expand_envs(envs), expand_methods(args.methods)
    controller, policy = robot(args)
    if args.si_params is not None and not Path(args.si_params).exists():
        raise ParameterError(f"--si-params {args.si_params}: no such file")
    if args.si_params is not None:
        _check_si_params(args.si_params)
    out = output_folder(args.out)
    tasks = runner.plan(env_ids, methods, episodes, args.seed, args.human, args.sensor, out,
                        policy=policy, controller=controller, si_params=args.si_params,
                        fast_forward=not args.no_fast_forward)
    if latest_id("TC5") in env_ids and policy is None and controller is None:
        tasks += runner.gvm_si_experiments(methods, args.seed, out, si_params=args.si_params)
    say = silent if args.quiet else phase
    count = len(set(env_ids))
    say(f"checking the layouts of {count} env{'s' if count > 1 else ''}...")
    invalid = _layout_warnings(env_ids)
    workers = args.workers or os.cpu_count() or 1
    runner.run(tasks, out / "results.csv", workers=workers, backend=args.backend,
               address=args.address, resume=args.resume, progress=not args.quiet)
    rows = runner.read_results(out / "results.csv")
    figures = draw_figures(out, say)
    settings = {"envs": envs, "methods": args.methods, "episodes": episodes, "seed": args.seed,
                "human": args.human, "sensor": args.sensor,
                "policy": policy or controller or "scripted",
                "si_params": args.si_params or "fitted (hri_safety_gym/data/si_params_fair.json)",
                "fast_forward": not args.no_fast_forward,
                "invalid layouts": ", ".join(invalid) or "none"}
    report = write_report(out, rows, settings, figures)
    failed = sum(r["status"] != "ok" for r in rows)
    print(f"wrote {out / 'results.csv'} ({len(rows)} episodes, {failed} failed) and {report}")
    return 0


def _check_si_params(path: str) -> None:
    """Read the GVM-SI parameter file of ``--si-params`` before any episode runs.

    Raises:
        ParameterError: naming the option, the file and what is wrong in it.
    """
    from hri_safety_gym.evaluation.fair import load_si_fit

    try:
        load_si_fit(path)
    except ParameterError as err:
        raise ParameterError(f"--si-params {err}") from None


def _layout_warnings(env_ids: list[str]) -> list[str]:
    """Check the layouts' validity (:func:`hri_safety_gym.baselines.validity.check`, the static
    checks of :mod:`hri_safety_gym.envs.validity`) before any method runs; print one warning
    per failed check and return the invalid ids (older versions are kept invalid as published,
    so this warns rather than stops)."""
    from hri_safety_gym.baselines.validity import check

    invalid = []
    for env_id in dict.fromkeys(env_ids):
        result = check(env_id)
        if not result.valid:
            invalid.append(env_id.split("/")[-1])
            for line in result.failures():
                print(f"warning: invalid layout: {line}", file=sys.stderr)
    return invalid
