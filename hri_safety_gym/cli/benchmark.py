"""``hri-safety-gym benchmark``: one method through the frozen protocol v1 (or v1-quick); a
scorecard next to the built-in methods' rows."""

from __future__ import annotations

import argparse
import os

from hri_safety_gym.cli.common import (
    add_robot_arguments,
    expand_envs,
    expand_methods,
    number,
    output_folder,
    robot,
)
from hri_safety_gym.errors import ParameterError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``benchmark``."""
    parser.add_argument("--method", default=None,
                        help="a method name or package.module:attribute spec (default: none; "
                             "required unless --record-builtins)")
    add_robot_arguments(parser)
    parser.add_argument("--quick", action="store_true",
                        help="the quick protocol v1-quick (under a minute per method on 2 idle "
                             "cores; default: v1, 1 to 4 min)")
    parser.add_argument("--workers", type=number(int, 1, strict=False), default=2,
                        help="processes (default 2)")
    parser.add_argument("--out", default=None,
                        help="output folder (default results/benchmark-<UTC time>)")
    parser.add_argument("--record-builtins", action="store_true",
                        help="re-record the shipped rows of every built-in method for the "
                             "protocol (hri_safety_gym/data/benchmark/<protocol>.json and "
                             "<protocol>-episodes.csv); resumes in --out, where a method with a "
                             "row.json is not run again (default off)")
    parser.add_argument("--envs", default=None,
                        help="with --record-builtins: re-run only these envs' episodes (e.g. "
                             "Setup3 after a change of its layout) and re-score the shipped "
                             "rows with them (default: every episode)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar (default off)")


def run(args: argparse.Namespace) -> int:
    """Score ``--method`` (or re-record the built-in rows); returns 0."""
    import platform

    from hri_safety_gym.evaluation import benchmark
    from hri_safety_gym.evaluation.protocol import V1, V1_QUICK

    protocol = V1_QUICK if args.quick else V1
    out = output_folder(args.out, "benchmark")
    if args.record_builtins:
        if args.method or args.controller or args.policy:
            raise ParameterError("--record-builtins records the built-in methods with the "
                                 "scripted robot: give no --method, --controller or --policy")
        if args.envs:
            rows = benchmark.rerecord_envs(protocol, expand_envs(args.envs), out,
                                           workers=args.workers, progress=not args.quiet)
            print(f"re-scored {benchmark.builtin_path(protocol)} ({len(rows)} methods, "
                  f"protocol {protocol.name}) with new episodes of {args.envs}")
            return 0
        rows = benchmark.record_builtins(protocol, out, workers=args.workers,
                                         progress=not args.quiet,
                                         machine=f"{platform.machine()}, "
                                                 f"{os.cpu_count()} cores")
        print(f"wrote {benchmark.builtin_path(protocol)} ({len(rows)} methods, protocol "
              f"{protocol.name})")
        return 0
    if args.envs:
        raise ParameterError("--envs goes with --record-builtins")
    if not args.method:
        raise ParameterError("benchmark needs --method (or --record-builtins)")
    method = expand_methods(args.method)[0]
    controller, policy = robot(args)
    row, report = benchmark.run_benchmark(protocol, method, out, controller, policy,
                                          workers=args.workers, progress=not args.quiet)
    print(f"wrote {report} (protocol {protocol.name}, {row['episodes']} episodes, "
          f"{row['failed']} failed, {row['wall_time_s']:.0f} s)")
    return 0
