"""Command line: ``hri-safety-gym list | evaluate | plot | record | check | smoke | stress |
falsify | benchmark | calibrate-fair | train`` (also ``python -m hri_safety_gym``).

``evaluate`` runs every (env, method, episode) and writes ``results.csv``, per-step traces of the
test cases in ``steps/``, the figures and ``report.md`` into a results folder; it is the command
when the first argument is an option (``hri-safety-gym --full``). Without arguments the command
prints its help. Errors exit with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path

from hri_safety_gym import __version__, _render_backend
from hri_safety_gym.envs import ENV_IDS, LATEST, LEGACY_IDS, SETUP_IDS, latest_id
from hri_safety_gym.envs.human import HUMAN_KINDS
from hri_safety_gym.errors import HRISafetyError, ParameterError, Stopped, UnknownNameError
from hri_safety_gym.safety.perception import SENSORS

DESCRIPTION = ("A Gymnasium/MuJoCo benchmark for human safety in close-proximity human-robot "
               "interaction: run the safety methods on the scenarios and test cases, and report, "
               "plot, record, check and stress-test them.")
"""The top-level ``--help`` text."""

QUICK_ENVS = "Setup1,Setup2,Setup6,TC1-6"
"""The default evaluation: three setups with much interaction, and every test case."""

DEFAULT_METHODS = "none,M-1,M-2,M-3,M-4,GVM-SI,M-4+Withdrawal"
"""The dissertation's comparison (section 3.3.3 and 4.3) plus Withdrawal."""

FULL_EPISODES = 10
"""Episodes per setup and method of ``--full`` (the dissertation's protocol, section 3.4.1)."""

EVALUATE_HUMANS = ("scripted", "stochastic")
"""``--human`` of ``evaluate``: the env's ``human=`` kinds that need no recording (the test cases'
humans are scripted whatever it says)."""


BACKENDS = ("local", "ray")
"""``--backend`` of ``evaluate``."""

_RANGE = re.compile(r"^(Setup|TC)(\d+)-(\d+)$")
_VERSION = re.compile(r"-v\d+$")


class UsageError(HRISafetyError):
    """A command-line argument argparse rejects (an unknown choice, a malformed number)."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (``main`` prints them, exit status 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        command = self.prog.removeprefix("hri-safety-gym").strip()
        raise UsageError(f"{command}: {message}" if command else message)


def _number(kind: type, low: float, strict: bool = True):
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


def _seed_list(text: str) -> list[int]:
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


def _robot(args: argparse.Namespace) -> tuple[str | None, str | None]:
    """``(--controller, --policy)`` checked before any episode: not both, the controller
    importable, the policy's file there."""
    from hri_safety_gym.evaluation.controllers import import_controller

    if args.controller is not None and args.policy is not None:
        raise ParameterError("give --policy or --controller, not both")
    if args.controller is not None:
        import_controller(args.controller)
    if args.policy is not None and not Path(args.policy).exists():
        raise ParameterError(f"--policy {args.policy}: no such file")
    return args.controller, args.policy


def _cmd_list(_: argparse.Namespace) -> int:
    from hri_safety_gym.methods import method_names

    print("envs:    " + " ".join(ENV_IDS))
    print("methods: " + " ".join(method_names()))
    print("humans:  " + " ".join(HUMAN_KINDS))
    print("sensors: " + " ".join(SENSORS))
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from hri_safety_gym.evaluation import runner
    from hri_safety_gym.evaluation.report import write_report

    if args.episodes is not None and args.episodes < 1:
        raise ParameterError(f"--episodes must be >= 1, got {args.episodes}")
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    envs = args.envs or (",".join(SETUP_IDS) if args.full else QUICK_ENVS)
    episodes = args.episodes or (FULL_EPISODES if args.full else 1)
    env_ids, methods = expand_envs(envs), expand_methods(args.methods)
    controller, policy = _robot(args)
    if args.si_params is not None and not Path(args.si_params).exists():
        raise ParameterError(f"--si-params {args.si_params}: no such file")
    if args.si_params is not None:
        _check_si_params(args.si_params)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%d-%H%M%S")
    out = Path(args.out) if args.out else Path("results") / stamp
    tasks = runner.plan(env_ids, methods, episodes, args.seed, args.human, args.sensor, out,
                        policy=policy, controller=controller, si_params=args.si_params,
                        fast_forward=not args.no_fast_forward)
    if latest_id("TC5") in env_ids and policy is None and controller is None:
        tasks += runner.gvm_si_experiments(methods, args.seed, out, si_params=args.si_params)
    say = _silent if args.quiet else _phase
    count = len(set(env_ids))
    say(f"checking the layouts of {count} env{'s' if count > 1 else ''}...")
    invalid = _layout_warnings(env_ids)
    workers = args.workers or os.cpu_count() or 1
    runner.run(tasks, out / "results.csv", workers=workers, backend=args.backend,
               address=args.address, resume=args.resume, progress=not args.quiet)
    rows = runner.read_results(out / "results.csv")
    figures = _figures(out, say)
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


def _cmd_validate(args: argparse.Namespace) -> int:
    from hri_safety_gym.baselines.validity import check

    failed = 0
    for env_id in expand_envs(args.envs):
        result = check(env_id, nominal=args.nominal and "/TC" not in env_id)
        failed += not result.valid
        print(f"{env_id}: {'valid' if result.valid else 'INVALID'}")
        for item in result.checks:
            print(f"  {item}")
    return 1 if failed else 0


def _phase(line: str) -> None:
    """Say on stderr what a command is doing while it shows nothing else."""
    print(line, file=sys.stderr, flush=True)


def _silent(_: str) -> None:
    """:func:`_phase` of ``--quiet``."""


def _figures(out: Path, say: Callable[[str], None] = _phase) -> list[Path]:
    """The figures of ``out`` (none when the plotting module is not installed)."""
    if importlib.util.find_spec("hri_safety_gym.evaluation.plots") is None:
        return []
    from hri_safety_gym.evaluation.plots import make_all

    say(f"drawing the figures into {out / 'figures'}...")
    return make_all(out)


def _cmd_plot(args: argparse.Namespace) -> int:
    from hri_safety_gym.evaluation.report import run_settings, write_report
    from hri_safety_gym.evaluation.runner import read_results

    out = Path(args.dir)
    if not (out / "results.csv").exists():
        raise ParameterError(f"{out}: no results.csv (run 'hri-safety-gym evaluate --out {out}')")
    settings = run_settings(out)
    figures = _figures(out)
    write_report(out, read_results(out / "results.csv"), settings, figures)
    print(f"wrote {len(figures)} figure files into {out / 'figures'}")
    return 0


def _cmd_record(args: argparse.Namespace) -> int:
    import gymnasium as gym

    from hri_safety_gym.evaluation.recording import check_animation_path, record_episode
    from hri_safety_gym.evaluation.runner import load_controller
    from hri_safety_gym.methods import make_method

    env_id = expand_envs(args.env)[0]
    method = expand_methods(args.method)[0]
    controller = load_controller(*_robot(args))
    out = check_animation_path(args.out)
    if args.allow_superhuman and not args.motion:
        raise ParameterError("--allow-superhuman needs --motion (a replayed motion file)")
    human = {"human": "replay", "motion_file": args.motion,
             "allow_superhuman": args.allow_superhuman} if args.motion else {}
    env = make_method(method, gym.make(env_id, render_mode="rgb_array", width=args.width,
                                       height=args.height, max_episode_seconds=args.seconds,
                                       **human))
    if getattr(env.unwrapped.motion, "superhuman", False):
        print(f"warning: superhuman motion: {env.unwrapped.motion.limit_report()}",
              file=sys.stderr)
    frames = record_episode(env, out, seed=args.seed, fps=args.fps, controller=controller)
    print(f"wrote {out} ({frames} frames)")
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    import pickle

    import gymnasium as gym
    import numpy as np
    from gymnasium.utils.env_checker import check_env

    from hri_safety_gym.evaluation.rollout import steps

    env_id = expand_envs(args.env)[0]
    with warnings.catch_warnings(record=True) as caught:   # Gymnasium's, printed plain below
        warnings.simplefilter("always")
        check_env(gym.make(env_id, max_episode_seconds=2.0).unwrapped, skip_render_check=True)
        runs = []
        for _ in range(2):
            env = gym.make(env_id, max_episode_seconds=2.0)
            runs.append(np.array([step.observation
                                  for step in steps(env, seed=0, max_steps=50)]))
    for message in dict.fromkeys(_plain(str(w.message)) for w in caught):
        print(f"warning: {message}", file=sys.stderr)
    if not np.array_equal(runs[0], runs[1]):
        raise HRISafetyError(f"{env_id}: two rollouts with the same seed differ")
    pickle.loads(pickle.dumps(env.unwrapped))
    print(f"{env_id}: check_env, seeded determinism and pickling OK")
    return 0


_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def _plain(message: str) -> str:
    """A Gymnasium warning without its colour codes and its ``WARN:`` prefix."""
    return _ANSI.sub("", message).removeprefix("WARN: ").strip()


def _cmd_smoke(args: argparse.Namespace) -> int:
    import json

    from hri_safety_gym.evaluation.smoke import SMOKE_ENVS, run_smoke, write_baseline

    controller, policy = _robot(args)
    if args.allow_superhuman and not args.motions:
        raise ParameterError("--allow-superhuman needs --motions (replayed motion files)")
    method = expand_methods(args.method)[0] if args.method else None
    if args.motions:
        from hri_safety_gym.evaluation.smoke import run_motions

        result = run_motions(args.motions, method=method, max_contacts=args.max_contacts,
                             policy=policy, controller_spec=controller,
                             allow_superhuman=args.allow_superhuman)
    else:
        envs = expand_envs(args.envs) if args.envs else list(SMOKE_ENVS)
        result = run_smoke(method=method or "M-4", envs=envs, seeds=args.seeds,
                           baseline=args.baseline, max_contacts=args.max_contacts,
                           max_slowdown=args.max_slowdown, policy=policy,
                           controller_spec=controller)
    print(result.table())
    if args.json:
        Path(args.json).write_text(json.dumps(result.to_json(), indent=2, default=str) + "\n")
    if args.write_baseline:
        print(f"wrote baseline {write_baseline(result, args.write_baseline)}")
    for failure in result.failures:
        print(f"FAIL {failure}", file=sys.stderr)
    print("smoke: passed" if result.passed else f"smoke: {len(result.failures)} failed")
    return 0 if result.passed else 1


def _cmd_stress(args: argparse.Namespace) -> int:
    from hri_safety_gym.evaluation import stress

    if args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    try:
        rates = [float(r) for r in args.rates.split(",") if r.strip()]
    except ValueError:
        raise ParameterError(f"--rates must be a comma list of numbers (per minute), got "
                             f"{args.rates!r}") from None
    envs = expand_envs(args.envs) if args.envs else list(stress.STRESS_ENVS)
    methods = expand_methods(args.methods)
    controller, policy = _robot(args)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%d-%H%M%S")
    out = Path(args.out) if args.out else Path("results") / f"stress-{stamp}"
    table, report = stress.run_stress(out, envs, rates, methods, args.seeds, args.seed,
                                      args.seconds, args.workers, args.resume,
                                      progress=not args.quiet, controller=controller,
                                      policy=policy)
    episodes = sum(line[-1]["episodes"] for line in table.values())
    failed = sum(line[-1]["failed"] for line in table.values())
    print(f"wrote {out / 'results.csv'} ({episodes} episodes, {failed} failed) and {report}")
    return 0


def _method_kwargs(text: str | None) -> dict[str, object]:
    """``"d_min=0,d_max=0.05"`` -> {"d_min": 0.0, "d_max": 0.05} (numbers, true/false, or
    strings)."""
    kwargs: dict[str, object] = {}
    for part in filter(None, (p.strip() for p in (text or "").split(","))):
        key, sep, value = part.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--method-kwargs must be key=value pairs, got {part!r}")
        value = value.strip()
        if value.lower() in ("true", "false"):
            kwargs[key.strip()] = value.lower() == "true"
            continue
        try:
            kwargs[key.strip()] = float(value)
        except ValueError:
            kwargs[key.strip()] = value
    return kwargs


def _cmd_falsify(args: argparse.Namespace) -> int:
    from hri_safety_gym.evaluation import falsify

    if args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    envs = expand_envs(args.envs or falsify.FALSIFY_ENVS)
    methods = expand_methods(args.methods)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%d-%H%M%S")
    out = Path(args.out) if args.out else Path("results") / f"falsify-{stamp}"
    progress = None if args.quiet else (lambda line: print(line, file=sys.stderr))
    lines, report = falsify.run_falsify(
        out, envs, methods, budget=args.budget, seed=args.seed,
        method_kwargs=_method_kwargs(args.method_kwargs), seconds=args.seconds,
        optimizer=args.optimizer, workers=args.workers, backend=args.backend,
        address=args.address, popsize=args.popsize, gif=not args.no_gif, progress=progress)
    failures = sum(line["robot_caused_found"] for line in lines)
    print(f"wrote {report}: {len(lines)} searches, {failures} found a robot-caused contact")
    return 0


def _cmd_benchmark(args: argparse.Namespace) -> int:
    import platform

    from hri_safety_gym.evaluation import benchmark
    from hri_safety_gym.evaluation.protocol import V1, V1_QUICK

    protocol = V1_QUICK if args.quick else V1
    stamp = datetime.now(timezone.utc).strftime("%Y%m%d-%H%M%S")
    out = Path(args.out) if args.out else Path("results") / f"benchmark-{stamp}"
    if args.record_builtins:
        if args.method or args.controller or args.policy:
            raise ParameterError("--record-builtins records the built-in methods with the "
                                 "scripted robot: give no --method, --controller or --policy")
        rows = benchmark.record_builtins(protocol, out, workers=args.workers,
                                         progress=not args.quiet,
                                         machine=f"{platform.machine()}, "
                                                 f"{os.cpu_count()} cores")
        print(f"wrote {benchmark.builtin_path(protocol)} ({len(rows)} methods, protocol "
              f"{protocol.name})")
        return 0
    if not args.method:
        raise ParameterError("benchmark needs --method (or --record-builtins)")
    method = expand_methods(args.method)[0]
    controller, policy = _robot(args)
    row, report = benchmark.run_benchmark(protocol, method, out, controller, policy,
                                          workers=args.workers, progress=not args.quiet)
    print(f"wrote {report} (protocol {protocol.name}, {row['episodes']} episodes, "
          f"{row['failed']} failed, {row['wall_time_s']:.0f} s)")
    return 0


def _add_robot_arguments(parser: argparse.ArgumentParser) -> None:
    """``--controller`` and ``--policy``: what drives the robot instead of the scripted
    policy."""
    parser.add_argument("--controller", default=None,
                        help="package.module:attribute, a callable obs -> action or an object "
                             "with predict() (default: the scripted policy)")
    parser.add_argument("--policy", default=None,
                        help="a saved SB3 policy, DIR/model.zip (default: the scripted policy)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hri-safety-gym`` command."""
    parser = _Parser(prog="hri-safety-gym", description=DESCRIPTION,
                     epilog="'hri-safety-gym --verbose <command>' first prints the version and "
                            "the render backend in use")
    sub = parser.add_subparsers(dest="command")
    sub.add_parser("list", help="list env ids, methods, humans and sensors")
    ev = sub.add_parser("evaluate", help="run episodes; write results.csv, traces, figures, "
                        "report.md (also the command of options alone, e.g. '--full')")
    ev.add_argument("--envs", default=None,
                    help=f"ids or ranges, e.g. Setup1-8,TC1-6 (default {QUICK_ENVS}; "
                         "Setup1-8 with --full)")
    ev.add_argument("--methods", default=DEFAULT_METHODS,
                    help=f"method names or package.module:attribute specs (default "
                         f"{DEFAULT_METHODS})")
    ev.add_argument("--episodes", type=_number(int, 1, strict=False), default=None,
                    help=f"episodes per env and method (default 1; {FULL_EPISODES} with --full)")
    ev.add_argument("--full", action="store_true",
                    help="the dissertation's protocol: setups 1..8, 10 episodes per method "
                         "(default off)")
    ev.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    ev.add_argument("--human", default="scripted", choices=EVALUATE_HUMANS,
                    help="scripted | stochastic (default scripted)")
    ev.add_argument("--sensor", default="suit", choices=SENSORS,
                    help="suit | depth (default suit)")
    ev.add_argument("--workers", type=_number(int, 1, strict=False), default=None,
                    help="processes (default: CPU count)")
    ev.add_argument("--backend", default="local", choices=BACKENDS,
                    help="local | ray (default local)")
    ev.add_argument("--address", default=None, help="Ray cluster address (default: local Ray)")
    _add_robot_arguments(ev)
    ev.add_argument("--si-params", default=None,
                    help="GVM-SI parameters from 'calibrate-fair' (default: the shipped fair fit, "
                         "hri_safety_gym/data/si_params_fair.json)")
    ev.add_argument("--out", default=None, help="output folder (default results/<UTC time>)")
    ev.add_argument("--resume", action="store_true",
                    help="skip episodes already in --out (refused if they were run with other "
                         "settings, see its settings.json; default off)")
    ev.add_argument("--no-fast-forward", action="store_true",
                    help="step stalled periodic episodes to the time limit instead of repeating "
                         "their last period (same metrics, slower; default off)")
    ev.add_argument("--quiet", action="store_true",
                    help="no progress bar and no phase lines on stderr (default off)")
    pl = sub.add_parser("plot", help="re-make the figures and report of a results folder "
                        "(keeping the run's settings)")
    pl.add_argument("dir", help="the results folder of 'evaluate' (its results.csv)")
    rec = sub.add_parser("record", help="a GIF or MP4 of one episode (headless)")
    rec.add_argument("env", help="env id or short name, e.g. TC1 (the latest version)")
    rec.add_argument("--method", default="none",
                     help="a method name or package.module:attribute spec (default none)")
    _add_robot_arguments(rec)
    rec.add_argument("--out", default="episode.gif",
                     help="the animation, .gif or .mp4 (default %(default)s)")
    rec.add_argument("--seconds", type=_number(float, 0.0), default=10.0,
                     help="simulated seconds (default %(default)g)")
    rec.add_argument("--seed", type=int, default=0, help="seed of the episode (default 0)")
    rec.add_argument("--fps", type=_number(float, 0.0), default=15.0,
                     help="frames per second, rounded to a whole number of control steps per "
                          "frame; plays in real time (default %(default)g)")
    rec.add_argument("--width", type=_number(int, 1, strict=False), default=480,
                     help="frame width in pixels (default %(default)s)")
    rec.add_argument("--height", type=_number(int, 1, strict=False), default=360,
                     help="frame height in pixels (default %(default)s)")
    rec.add_argument("--motion", default=None,
                     help="replay this motion file as the human (e.g. one of falsify's; "
                          "default: the env's scripted human)")
    rec.add_argument("--allow-superhuman", action="store_true",
                     help="replay a --motion beyond the human limits (palm 2 m/s and "
                          "16.4 m/s^2, arm points 3 m/s, shoulder ranges) instead of refusing "
                          "it (default off)")
    val = sub.add_parser("validate", help="the layouts' validity checks; exit 1 if "
                         "one fails")
    val.add_argument("--envs", default="Setup1-8,TC1-6", help="default Setup1-8,TC1-6 (latest)")
    val.add_argument("--nominal", action="store_true",
                     help="also run each setup with no method (completes without contact; "
                          "default off)")
    chk = sub.add_parser("check", help="run the API checks on one id")
    chk.add_argument("env", help="env id or short name, e.g. TC3 (the latest version)")
    sm = sub.add_parser("smoke", help="short safety regression check for CI (exit 1 on failure)")
    _add_robot_arguments(sm)
    sm.add_argument("--method", default=None,
                    help="the safety method (default M-4; with --motions: the method each "
                         "motion was found with, and its keywords)")
    sm.add_argument("--motions", default=None,
                    help="replay the motions saved by 'falsify' in this folder (or its "
                         "motions/) instead of the smoke episodes (default: the smoke "
                         "episodes)")
    sm.add_argument("--allow-superhuman", action="store_true",
                    help="with --motions: replay motions beyond the human limits (marked "
                         "'superhuman motion') instead of failing them (default off)")
    sm.add_argument("--envs", default=None, help="default: TC1-6, Setup1, Setup2 (short)")
    sm.add_argument("--seeds", type=_seed_list, default=[0], help="comma list (default 0)")
    sm.add_argument("--baseline", default=None,
                    help="baseline file of --write-baseline (default: none, no slowdown check)")
    sm.add_argument("--max-contacts", type=_number(int, 0, strict=False), default=0,
                    help="robot-caused contact steps allowed per episode (default 0)")
    sm.add_argument("--max-slowdown", type=_number(float, 0.0, strict=False), default=0.10,
                    help="allowed completion-time increase over the baseline (default 0.10)")
    sm.add_argument("--json", default=None,
                    help="write the results as JSON to this file (default: none)")
    sm.add_argument("--write-baseline", default=None,
                    help="record this run as a baseline in this file (default: none)")
    from hri_safety_gym.evaluation import stress

    rates = ",".join(f"{r:g}" for r in stress.STRESS_RATES)
    methods = ",".join(stress.STRESS_METHODS)
    st = sub.add_parser("stress", help="a stochastic human at high irruption rates: contacts "
                        "by cause, ISO/TS 15066 verdicts; write results.csv, stress.md")
    st.add_argument("--envs", default=None, help="setups (default "
                    + ",".join(e.split("/")[-1].split("-")[0] for e in stress.STRESS_ENVS) + ")")
    st.add_argument("--rates", default=rates,
                    help=f"irruption rates per minute, comma list (default {rates})")
    st.add_argument("--methods", default=methods,
                    help=f"method names or package.module:attribute specs (default {methods})")
    _add_robot_arguments(st)
    st.add_argument("--seeds", type=int, default=stress.STRESS_SEEDS,
                    help=f"episodes per env, rate, method (default {stress.STRESS_SEEDS})")
    st.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    st.add_argument("--seconds", type=float, default=stress.STRESS_SECONDS,
                    help=f"simulated seconds per episode (default {stress.STRESS_SECONDS:g})")
    st.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    st.add_argument("--out", default=None, help="output folder (default results/stress-<UTC>)")
    st.add_argument("--resume", action="store_true",
                    help="skip episodes already in --out (refused if they were run with other "
                         "settings, see its settings.json; default off)")
    st.add_argument("--quiet", action="store_true", help="no progress bar (default off)")
    from hri_safety_gym.evaluation import falsify

    fm = ",".join(falsify.FALSIFY_METHODS)
    fa = sub.add_parser("falsify", help="search the human's motion for failures of the methods; "
                        "write the worst motions as replayable files, falsify.md")
    fa.add_argument("--envs", "--env", default=None,
                    help=f"envs (default {falsify.FALSIFY_ENVS})")
    fa.add_argument("--methods", "--method", default=fm,
                    help=f"method names or package.module:attribute specs (default {fm})")
    fa.add_argument("--method-kwargs", default=None,
                    help="keywords of every method, e.g. d_min=0,d_max=0.05 (a weakened AVM; "
                         "default: none, the methods' defaults)")
    fa.add_argument("--budget", type=_number(int, 1, strict=False),
                    default=falsify.DEFAULT_BUDGET,
                    help=f"candidate motions per env and method (default "
                         f"{falsify.DEFAULT_BUDGET})")
    fa.add_argument("--seed", type=int, default=0,
                    help="seed of the search and the episodes (default 0)")
    fa.add_argument("--seconds", type=_number(float, 0.0), default=falsify.DEFAULT_SECONDS,
                    help=f"simulated seconds per episode (default {falsify.DEFAULT_SECONDS:g})")
    fa.add_argument("--optimizer", default="cma", choices=falsify.OPTIMIZERS,
                    help="cma (CMA-ES) | random (default cma)")
    fa.add_argument("--popsize", type=_number(int, 2, strict=False), default=None,
                    help="candidates per generation (default CMA-ES's 4 + 3 ln n)")
    fa.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    fa.add_argument("--backend", default="local", choices=BACKENDS,
                    help="local | ray (default local)")
    fa.add_argument("--address", default=None, help="Ray cluster address (default: local Ray)")
    fa.add_argument("--out", default=None, help="output folder (default results/falsify-<UTC>)")
    fa.add_argument("--no-gif", action="store_true",
                    help="no GIF of the worst case (default off)")
    fa.add_argument("--quiet", action="store_true", help="no progress lines (default off)")
    bm = sub.add_parser("benchmark", help="one method through the frozen protocol v1 (or "
                        "v1-quick); write a scorecard next to the built-in methods' rows")
    bm.add_argument("--method", default=None,
                    help="a method name or package.module:attribute spec (default: none; "
                         "required unless --record-builtins)")
    _add_robot_arguments(bm)
    bm.add_argument("--quick", action="store_true",
                    help="the quick protocol v1-quick (about 2 min on 2 cores; default: v1, "
                         "about 15 min)")
    bm.add_argument("--workers", type=_number(int, 1, strict=False), default=2,
                    help="processes (default 2)")
    bm.add_argument("--out", default=None,
                    help="output folder (default results/benchmark-<UTC time>)")
    bm.add_argument("--record-builtins", action="store_true",
                    help="re-record the shipped rows of every built-in method for the protocol "
                         "(hri_safety_gym/data/benchmark/<protocol>.json; default off)")
    bm.add_argument("--quiet", action="store_true", help="no progress bar (default off)")
    for name, module, attr in _PLUGINS:
        adder = (getattr(importlib.import_module(module), attr, None)
                 if importlib.util.find_spec(module) is not None else None)
        if adder is not None:
            adder(sub.add_parser(name, help=_PLUGIN_HELP[name]))
    return parser


_PLUGINS = (("calibrate-fair", "hri_safety_gym.evaluation.fair", "add_calibrate_fair_arguments"),
            ("train", "hri_safety_gym.rl", "add_train_arguments"),
            ("train-table", "hri_safety_gym.rl.cli", "add_train_table_arguments"))
_PLUGIN_HELP = {"calibrate-fair": "fit GVM-SI to AVM on a simple approach (section 4.3.1)",
                "train": "train an SB3 policy, optionally inside a safety filter",
                "train-table": "train and evaluate the safe-RL baseline table"}
_RUNNERS = {"calibrate-fair": ("hri_safety_gym.evaluation.fair", "run_calibrate_fair"),
            "train": ("hri_safety_gym.rl", "run_train"),
            "train-table": ("hri_safety_gym.rl.cli", "run_train_table")}


STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT)
"""Signals that stop a command cleanly: its worker processes end, the exit status is 128 + the
signal's number (143, 130)."""


@contextmanager
def _stopped_by_signals() -> Iterator[None]:
    """While the command runs, SIGTERM and SIGINT raise :class:`~hri_safety_gym.errors.Stopped`
    in it (so its process pools are stopped on the way out); a second one ends the process at
    once. Only the main thread can set handlers; elsewhere nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, _frame: object) -> None:
        for number in STOP_SIGNALS:
            signal.signal(number, signal.SIG_DFL)
        raise Stopped(signum)

    previous = {number: signal.signal(number, stop) for number in STOP_SIGNALS}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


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
    commands = {"list": _cmd_list, "evaluate": _cmd_evaluate, "plot": _cmd_plot,
                "record": _cmd_record, "check": _cmd_check, "smoke": _cmd_smoke,
                "stress": _cmd_stress, "validate": _cmd_validate, "falsify": _cmd_falsify,
                "benchmark": _cmd_benchmark}
    try:
        args = build_parser().parse_args(argv)
        with _stopped_by_signals():
            if args.command in _RUNNERS:
                module, attr = _RUNNERS[args.command]
                return getattr(importlib.import_module(module), attr)(args)
            return commands[args.command](args)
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


if __name__ == "__main__":
    sys.exit(main())
