"""Command line: ``hri-safety-gym list | evaluate | plot | record | validate | check | smoke |
stress | falsify | benchmark | calibrate-fair | train | train-table`` (also
``python -m hri_safety_gym``).

``evaluate`` runs every (env, method, episode) and writes ``results.csv``, per-step traces of the
test cases in ``steps/``, the figures and ``report.md`` into a results folder; it is the command
when the first argument is an option (``hri-safety-gym --full``). Without arguments the command
prints its help. Errors exit with status 2 and one line on stderr.

Each command is a module with ``add_arguments(parser)`` and ``run(args) -> int``
(``hri_safety_gym.cli.evaluate``, ``hri_safety_gym.cli.falsify``, ...; ``list`` is
``hri_safety_gym.cli.listing``), and :data:`~hri_safety_gym.cli.COMMANDS` is the one table of
them that :func:`~hri_safety_gym.cli.build_parser` and :func:`~hri_safety_gym.cli.main` read;
what the commands share is in ``hri_safety_gym.cli.common``.
"""

from __future__ import annotations

import argparse
import sys

from hri_safety_gym import __version__, _render_backend
from hri_safety_gym.cli.common import (
    BACKENDS,
    STOP_SIGNALS,
    Parser,
    UsageError,
    expand_envs,
    expand_methods,
    stopped_by_signals,
)
from hri_safety_gym.cli.evaluate import (
    DEFAULT_METHODS,
    EVALUATE_HUMANS,
    FULL_EPISODES,
    QUICK_ENVS,
)
from hri_safety_gym.cli.registry import COMMANDS, Command
from hri_safety_gym.errors import HRISafetyError, Stopped

__all__ = ["BACKENDS", "COMMANDS", "DEFAULT_METHODS", "DESCRIPTION", "EVALUATE_HUMANS",
           "FULL_EPISODES", "QUICK_ENVS", "STOP_SIGNALS", "Command", "UsageError",
           "build_parser", "expand_envs", "expand_methods", "main"]

DESCRIPTION = ("A Gymnasium/MuJoCo benchmark for human safety in close-proximity human-robot "
               "interaction: run the safety methods on the scenarios and test cases, and report, "
               "plot, record, check and stress-test them.")
"""The top-level ``--help`` text."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hri-safety-gym`` command: a subparser for each installed
    command of :data:`~hri_safety_gym.cli.COMMANDS`."""
    parser = Parser(prog="hri-safety-gym", description=DESCRIPTION,
                    epilog="'hri-safety-gym --verbose <command>' first prints the version and "
                           "the render backend in use")
    sub = parser.add_subparsers(dest="command")
    for command in COMMANDS:
        add_arguments = command.adder()
        if add_arguments is not None:
            add_arguments(sub.add_parser(command.name, help=command.help))
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 with the help for no arguments, 2 with one line on
    stderr for a bad argument or a ``MUJOCO_GL`` MuJoCo refuses, 128 + the signal's number when
    SIGTERM or SIGINT stopped it)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--verbose"]:       # before the command: say how the run is set up
        argv.pop(0)
        print(f"hri-safety-gym {__version__}; {_render_backend.describe()}", file=sys.stderr)
    if not argv:
        build_parser().print_help()
        return 0
    if argv[0].startswith("-") and argv[0] not in ("-h", "--help"):
        argv.insert(0, "evaluate")
    commands = {command.name: command for command in COMMANDS}
    try:
        args = build_parser().parse_args(argv)
        with stopped_by_signals():
            return commands[args.command].handler()(args)
    except HRISafetyError as err:
        print(f"hri-safety-gym: {err}", file=sys.stderr)
        return 2
    except RuntimeError as err:     # MuJoCo and dm_control refuse a bad MUJOCO_GL on import
        hint = _render_backend.invalid_backend_hint(err)
        if hint is None:
            raise
        print(f"hri-safety-gym: {hint}", file=sys.stderr)
        return 2
    except Stopped as stop:
        print(f"hri-safety-gym: {args.command} {stop}", file=sys.stderr)
        return 128 + stop.signum
