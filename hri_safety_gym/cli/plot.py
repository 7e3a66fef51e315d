"""``hri-safety-gym plot``: re-make the figures and the report of a results folder, keeping the
run's settings."""

from __future__ import annotations

import argparse
from pathlib import Path

from hri_safety_gym.cli.common import draw_figures
from hri_safety_gym.errors import ParameterError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``plot``."""
    parser.add_argument("dir", help="the results folder of 'evaluate' (its results.csv)")


def run(args: argparse.Namespace) -> int:
    """Write the figures and ``report.md`` of ``args.dir``; returns 0."""
    from hri_safety_gym.evaluation.report import run_settings, write_report
    from hri_safety_gym.evaluation.runner import read_results

    out = Path(args.dir)
    if not (out / "results.csv").exists():
        raise ParameterError(f"{out}: no results.csv (run 'hri-safety-gym evaluate --out {out}')")
    settings = run_settings(out)
    figures = draw_figures(out)
    write_report(out, read_results(out / "results.csv"), settings, figures)
    print(f"wrote {len(figures)} figure files into {out / 'figures'}")
    return 0
