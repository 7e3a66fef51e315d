"""``hri-safety-gym falsify``: search the human's motion for failures of the methods; write the
worst motions as replayable files and ``falsify.md``."""

from __future__ import annotations

import argparse
import sys

from hri_safety_gym.cli.common import BACKENDS, expand_envs, expand_methods, number, output_folder
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation import falsify


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``falsify``."""
    methods = ",".join(falsify.FALSIFY_METHODS)
    parser.add_argument("--envs", "--env", default=None,
                        help=f"envs (default {falsify.FALSIFY_ENVS})")
    parser.add_argument("--methods", "--method", default=methods,
                        help=f"method names or package.module:attribute specs (default "
                             f"{methods})")
    parser.add_argument("--method-kwargs", default=None,
                        help="keywords of every method, e.g. d_min=0,d_max=0.05 (a weakened "
                             "AVM; default: none, the methods' defaults)")
    parser.add_argument("--budget", type=number(int, 1, strict=False),
                        default=falsify.DEFAULT_BUDGET,
                        help=f"candidate motions per env and method (default "
                             f"{falsify.DEFAULT_BUDGET})")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the search and the episodes (default 0)")
    parser.add_argument("--seconds", type=number(float, 0.0), default=falsify.DEFAULT_SECONDS,
                        help=f"simulated seconds per episode (default "
                             f"{falsify.DEFAULT_SECONDS:g})")
    parser.add_argument("--optimizer", default="cma", choices=falsify.OPTIMIZERS,
                        help="cma (CMA-ES) | random (default cma)")
    parser.add_argument("--popsize", type=number(int, 2, strict=False), default=None,
                        help="candidates per generation (default CMA-ES's 4 + 3 ln n)")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--backend", default="local", choices=BACKENDS,
                        help="local | ray (default local)")
    parser.add_argument("--address", default=None,
                        help="Ray cluster address (default: local Ray)")
    parser.add_argument("--out", default=None,
                        help="output folder (default results/falsify-<UTC>)")
    parser.add_argument("--no-gif", action="store_true",
                        help="no GIF of the worst case (default off)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines (default off)")


def run(args: argparse.Namespace) -> int:
    """Run the searches and write their report; returns 0."""
    if args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    envs = expand_envs(args.envs or falsify.FALSIFY_ENVS)
    methods = expand_methods(args.methods)
    out = output_folder(args.out, "falsify")
    progress = None if args.quiet else (lambda line: print(line, file=sys.stderr))
    lines, report = falsify.run_falsify(
        out, envs, methods, budget=args.budget, seed=args.seed,
        method_kwargs=_method_kwargs(args.method_kwargs), seconds=args.seconds,
        optimizer=args.optimizer, workers=args.workers, backend=args.backend,
        address=args.address, popsize=args.popsize, gif=not args.no_gif, progress=progress)
    failures = sum(line["robot_caused_found"] for line in lines)
    print(f"wrote {report}: {len(lines)} searches, {failures} found a robot-caused contact")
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
