"""What the commands share: the parser's one-line errors, argument types, env and method lists,
the robot options, the output folder, the phase lines and figures, and stopping on a signal."""

from __future__ import annotations

import argparse
import importlib.util
import re
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path

from hri_safety_gym.envs import ENV_IDS, LATEST, LEGACY_IDS
from hri_safety_gym.errors import HRISafetyError, ParameterError, Stopped, UnknownNameError

BACKENDS = ("local", "ray")
"""``--backend`` of ``evaluate`` and ``falsify``."""

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT)
"""Signals that stop a command cleanly: its worker processes end, the exit status is 128 + the
signal's number (143, 130)."""

_RANGE = re.compile(r"^(Setup|TC)(\d+)-(\d+)$")
_VERSION = re.compile(r"-v\d+$")


class UsageError(HRISafetyError):
    """A command-line argument argparse rejects (an unknown choice, a malformed number)."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (``main`` prints them, exit status 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        command = self.prog.removeprefix("hri-safety-gym").strip()
        raise UsageError(f"{command}: {message}" if command else message)


def number(kind: type, low: float, strict: bool = True):
    """An argparse ``type=`` that parses ``kind`` and accepts values > ``low`` (>= if not
    ``strict``)."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {'an int' if kind is int else 'a number'}"
                                             f", got {text!r}") from None
        if not (value > low if strict else value >= low) or value != value:
            raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} {low}, got "
                                             f"{text!r}")
        return value
    parse.__name__ = kind.__name__  # argparse names the type in its messages
    return parse


def seed_list(text: str) -> list[int]:
    """``"0,1,2"`` -> [0, 1, 2] (at least one int)."""
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a comma list of ints, got {text!r}") from None
    if not seeds:
        raise argparse.ArgumentTypeError(f"must name at least one seed, got {text!r}")
    return seeds


def expand_envs(spec: str) -> list[str]:
    """``"Setup1-8,TC1-6"``, short names (``TC3``, the latest version of each,
    :data:`hri_safety_gym.envs.LATEST`) or versioned names and full ids (``TC3-v0``,
    ``HRISafety/TC3-v0``) -> env ids, in the given order.

    Raises:
        UnknownNameError: an env name or id that is not registered (the message lists the
            valid ones and the closest, e.g. ``Setup1`` for ``setup1``).
    """
    ids: list[str] = []
    for part in filter(None, (p.strip() for p in spec.split(","))):
        name = part.split("/")[-1]
        version = _VERSION.search(name)
        name = _VERSION.sub("", name)
        match = _RANGE.match(name)
        names = ([f"{match.group(1)}{i}" for i in range(int(match.group(2)),
                                                         int(match.group(3)) + 1)]
                 if match else [name])
        for short in names:
            if short not in LATEST:
                raise UnknownNameError("env", short, LATEST,
                                       hint="or a range (Setup1-8), a version (TC3-v2) or an "
                                            "id (HRISafety/TC3-v2)")
            suffix = version.group(0) if version else f"-v{LATEST[short]}"
            ids.append(f"HRISafety/{short}{suffix}")
    known = ENV_IDS + LEGACY_IDS
    for env_id in ids:
        if env_id not in known:
            raise UnknownNameError("env", env_id, known)
    return ids


def expand_methods(spec: str) -> list[str]:
    """``"none,M-4,my_pkg.filters:Half"`` -> method specs, each resolved (imported) here so
    that a bad one fails before any episode (:func:`hri_safety_gym.methods.resolve_method`:
    errors list the known names)."""
    from hri_safety_gym.methods import resolve_method

    methods = [m.strip() for m in spec.split(",") if m.strip()]
    for method in methods:
        resolve_method(method)
    return methods


def add_robot_arguments(parser: argparse.ArgumentParser) -> None:
    """``--controller`` and ``--policy``: what drives the robot instead of the scripted
    policy."""
    parser.add_argument("--controller", default=None,
                        help="package.module:attribute, a callable obs -> action or an object "
                             "with predict() (default: the scripted policy)")
    parser.add_argument("--policy", default=None,
                        help="a saved SB3 policy, DIR/model.zip (default: the scripted policy)")


def robot(args: argparse.Namespace) -> tuple[str | None, str | None]:
    """``(--controller, --policy)`` of :func:`add_robot_arguments`, checked before any episode:
    not both, the controller importable, the policy's file there."""
    from hri_safety_gym.evaluation.controllers import import_controller

    if args.controller is not None and args.policy is not None:
        raise ParameterError("give --policy or --controller, not both")
    if args.controller is not None:
        import_controller(args.controller)
    if args.policy is not None and not Path(args.policy).exists():
        raise ParameterError(f"--policy {args.policy}: no such file")
    return args.controller, args.policy


def output_folder(out: str | None, prefix: str = "") -> Path:
    """``--out``, else ``results/<prefix>-<UTC time>`` (``results/<UTC time>`` without a
    prefix)."""
    if out:
        return Path(out)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%d-%H%M%S")
    return Path("results") / (f"{prefix}-{stamp}" if prefix else stamp)


def phase(line: str) -> None:
    """Say on stderr what a command is doing while it shows nothing else."""
    print(line, file=sys.stderr, flush=True)


def silent(_: str) -> None:
    """:func:`phase` of ``--quiet``."""


def draw_figures(out: Path, say: Callable[[str], None] = phase) -> list[Path]:
    """The figures of the results folder ``out`` (none when the plotting module is not
    installed)."""
    if importlib.util.find_spec("hri_safety_gym.evaluation.plots") is None:
        return []
    from hri_safety_gym.evaluation.plots import make_all

    say(f"drawing the figures into {out / 'figures'}...")
    return make_all(out)


@contextmanager
def stopped_by_signals() -> Iterator[None]:
    """While the command runs, SIGTERM and SIGINT raise :class:`~hri_safety_gym.errors.Stopped`
    in it (so its process pools are stopped on the way out); a second one ends the process at
    once. Only the main thread can set handlers; elsewhere nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, _frame: object) -> None:
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_DFL)
        raise Stopped(signum)

    previous = {sig: signal.signal(sig, stop) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
