"""``hri-safety-gym falsify``: one search per (env, method) and all its outputs in a folder.

:func:`run_falsify` writes ``falsify.md`` (a table per method), ``summary.json``,
``history.csv``, the worst motions under ``motions/``, ``figures/convergence.png|svg`` and
``worst.gif`` (the worst case, as ``record`` films it), evaluating every search on one
:class:`~hri_safety_gym.evaluation.backends.Backend` kept open for the whole run.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.evaluation.backends import Backend
from hri_safety_gym.evaluation.falsify.outputs import (
    falsify_markdown,
    motion_stem,
    plot_convergence,
    save_worst,
    summary_line,
    write_history,
)
from hri_safety_gym.evaluation.falsify.searches import (
    DEFAULT_BUDGET,
    N_WORST,
    SearchResult,
    robustness_key,
    search,
)
from hri_safety_gym.evaluation.falsify.space import DEFAULT_SECONDS, SearchSpace

FALSIFY_ENVS = "TC1,TC5,Setup1,Setup2"
"""The default envs (short names: the current version, :func:`hri_safety_gym.cli.expand_envs`)."""
FALSIFY_METHODS = ("M-3", "M-4", "GVM-SI", "M-4+Withdrawal", "GVM-SSM")
"""The default methods."""


def run_falsify(out_dir: Path, envs: Sequence[str], methods: Sequence[str],
                budget: int = DEFAULT_BUDGET, seed: int = 0,
                method_kwargs: dict[str, Any] | None = None, seconds: float = DEFAULT_SECONDS,
                optimizer: str = "cma", workers: int = 2, backend: str = "local",
                address: str | None = None, popsize: int | None = None, gif: bool = True,
                n_worst: int = N_WORST, progress: Callable[[str], None] | None = None
                ) -> tuple[list[dict[str, Any]], Path]:
    """One search per (env, method) into ``out_dir`` (see the module docstring); returns the
    report's table as data
    (:func:`~hri_safety_gym.evaluation.falsify.outputs.summary_line`) and the report's path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    results, lines = [], []
    with Backend(workers, backend, address) as pool:
        for env_id in envs:
            for method in methods:
                result = search(env_id, method, budget, seed, method_kwargs, seconds,
                                optimizer, pool, popsize, progress=progress)
                saved = save_worst(result, out_dir / "motions", n_worst, pool)
                results.append(result)
                lines.append(summary_line(result, saved))
    write_history(results, out_dir / "history.csv")
    figures = [str(p.relative_to(out_dir)) for p in plot_convergence(results,
                                                                     out_dir / "figures")]
    gif_name = None
    if gif:
        gif_name = _record_worst(results, out_dir)
    settings = {"envs": ",".join(e.split("/")[-1] for e in envs), "methods": ",".join(methods),
                "method_kwargs": method_kwargs or "none", "budget": budget, "seed": seed,
                "episode": f"{seconds:g} s", "optimizer": optimizer, "workers": workers,
                "backend": backend}
    report = out_dir / "falsify.md"
    report.write_text(falsify_markdown(lines, settings, figures, gif_name))
    (out_dir / "summary.json").write_text(json.dumps(
        {"settings": {k: str(v) for k, v in settings.items()}, "searches": lines},
        indent=2, default=_json_default) + "\n")
    return lines, report


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, SearchSpace):
        return asdict(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _record_worst(results: Sequence[SearchResult], out_dir: Path) -> str | None:
    """``worst.gif``: the lowest-robustness motion over every search, as ``record`` films it."""
    from hri_safety_gym.evaluation.recording import record_episode
    from hri_safety_gym.methods import make_method

    ranked = [(r.worst(1)[0].robustness, i, r) for i, r in enumerate(results) if r.worst(1)]
    if not ranked:
        return None
    _, _, worst = min(ranked, key=lambda t: (robustness_key(t[0]), t[1]))
    motion = out_dir / "motions" / f"{motion_stem(worst, 1)}.csv"
    env = make_method(worst.method, gym.make(
        worst.env_id, human="replay", motion_file=str(motion), render_mode="rgb_array",
        width=480, height=360, max_episode_seconds=worst.space.seconds), **worst.method_kwargs)
    record_episode(env, out_dir / "worst.gif", seed=worst.seed, fps=15.0)
    return "worst.gif"
