"""The table of commands: the parser has a subcommand for each installed command, in its order,
and an optional command whose module is not installed is left out."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from hri_safety_gym import cli
from hri_safety_gym.cli import COMMANDS, Command, build_parser


def _subcommand_names(parser: argparse.ArgumentParser) -> list[str]:
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return list(sub.choices)


def test_the_parser_has_every_command_in_the_order_of_the_table():
    assert _subcommand_names(build_parser()) == [command.name for command in COMMANDS]
    assert len({command.name for command in COMMANDS}) == len(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS, ids=lambda command: command.name)
def test_every_command_has_its_options_and_its_handler(command):
    assert callable(command.adder()) and callable(command.handler())


def test_an_optional_command_that_is_not_installed_is_left_out(monkeypatch):
    missing = Command("extra", "a command of a missing extra", "hri_safety_gym.no_such_module",
                      optional=True)
    absent = Command("absent", "a module without the options function", "hri_safety_gym.cli",
                     add_arguments="no_such_function", optional=True)
    assert missing.adder() is None and absent.adder() is None
    monkeypatch.setattr(cli, "COMMANDS", (*COMMANDS, missing, absent))
    assert _subcommand_names(build_parser()) == [command.name for command in COMMANDS]


def test_a_builtin_command_without_its_module_fails_loudly():
    with pytest.raises(ModuleNotFoundError):
        Command("broken", "no module", "hri_safety_gym.no_such_module").adder()


@pytest.mark.parametrize("module", ["hri_safety_gym", "hri_safety_gym.cli"])
def test_the_command_line_runs_as_a_module(module):
    done = subprocess.run([sys.executable, "-m", module, "list"], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0, done.stderr
    assert "HRISafety/Setup1-v3" in done.stdout
