"""The commands of ``hri-safety-gym``: one table, read by the parser and by ``main``."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Command:
    """One command: its name, its line in ``hri-safety-gym --help`` and the module that defines
    its options (``add_arguments(parser)``) and its handler (``run(args) -> int``, the exit
    code), imported only when the parser is built. An ``optional`` command is left out of the
    parser when its module or its options function is not installed."""

    name: str
    help: str
    module: str
    add_arguments: str = "add_arguments"
    run: str = "run"
    optional: bool = False

    def adder(self) -> Callable[[argparse.ArgumentParser], object] | None:
        """The function that adds the command's options to its subparser; None for an optional
        command that is not installed."""
        if self.optional and importlib.util.find_spec(self.module) is None:
            return None
        module = importlib.import_module(self.module)
        if self.optional:
            return getattr(module, self.add_arguments, None)
        return getattr(module, self.add_arguments)

    def handler(self) -> Callable[[argparse.Namespace], int]:
        """The function that runs the command on its parsed arguments."""
        return getattr(importlib.import_module(self.module), self.run)


COMMANDS = (
    Command("list", "list env ids, methods, humans and sensors", "hri_safety_gym.cli.listing"),
    Command("evaluate", "run episodes; write results.csv, traces, figures, report.md (also the "
            "command of options alone, e.g. '--full')", "hri_safety_gym.cli.evaluate"),
    Command("plot", "re-make the figures and report of a results folder (keeping the run's "
            "settings)", "hri_safety_gym.cli.plot"),
    Command("record", "a GIF or MP4 of one episode (headless)", "hri_safety_gym.cli.record"),
    Command("validate", "the layouts' validity checks; exit 1 if one fails",
            "hri_safety_gym.cli.validate"),
    Command("check", "run the API checks on one id", "hri_safety_gym.cli.check"),
    Command("smoke", "short safety regression check for CI (exit 1 on failure)",
            "hri_safety_gym.cli.smoke"),
    Command("stress", "a stochastic human at high irruption rates: contacts by cause, ISO/TS "
            "15066 verdicts; write results.csv, stress.md", "hri_safety_gym.cli.stress"),
    Command("falsify", "search the human's motion for failures of the methods; write the worst "
            "motions as replayable files, falsify.md", "hri_safety_gym.cli.falsify"),
    Command("benchmark", "one method through the frozen protocol v1 (or v1-quick); write a "
            "scorecard next to the built-in methods' rows", "hri_safety_gym.cli.benchmark"),
    Command("calibrate-fair", "fit GVM-SI to AVM on a simple approach (section 4.3.1)",
            "hri_safety_gym.evaluation.fair", "add_calibrate_fair_arguments",
            "run_calibrate_fair", optional=True),
    Command("train", "train an SB3 policy, optionally inside a safety filter",
            "hri_safety_gym.rl.cli", "add_train_arguments", "run_train", optional=True),
    Command("train-table", "train and evaluate the safe-RL baseline table",
            "hri_safety_gym.rl.cli", "add_train_table_arguments", "run_train_table",
            optional=True),
)
"""Every command, in the order of ``--help``. ``calibrate-fair``, ``train`` and ``train-table``
live in their subsystems' modules and are optional (training itself needs the ``rl`` extra)."""
