"""Figures of an evaluation, each the counterpart of a dissertation figure (PNG + SVG).

Every ``plot_*`` function writes ``<stem>.png`` and ``<stem>.svg`` into ``fig_dir`` and returns
the paths; it raises :class:`MissingDataError` when its data is absent. :func:`make_all` makes every
figure an evaluation folder supports (``results.csv``, ``steps/<env>__<method>__ep<k>.csv``) into
``<folder>/figures``. Figures are drawn on :class:`matplotlib.figure.Figure` objects (the Agg
canvas, no pyplot state), so they are safe in worker processes and headless.
"""

from __future__ import annotations

import csv
import logging
import re
import zlib
from collections import defaultdict
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
from matplotlib import rc_context
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from hri_safety_gym.errors import HRISafetyError
from hri_safety_gym.safety import (
    AVMFilter,
    AVMParams,
    DistanceScalingFilter,
    SafetyFilter,
    SafetyState,
    SIParams,
    StopInWorkspaceFilter,
    danger_score,
    restriction,
)
from hri_safety_gym.safety.calibration import (
    CALIBRATION_SPEED,
    TARGETS_CASE_II,
    TARGETS_CASE_III,
)

logger = logging.getLogger(__name__)

METHOD_ORDER = ("none", "M-1", "M-2", "M-3", "M-4", "GVM-SI", "M-4+Withdrawal", "GVM-SSM",
                "GVM-PFL")
"""Methods in the order legends and bar groups list them (others follow alphabetically)."""
_PALETTE = ("#7f7f7f", "#d62728", "#ff7f0e", "#2ca02c", "#1f77b4", "#9467bd", "#17becf",
            "#8c564b", "#e377c2", "#bcbd22")
_DASHES = ("-", "--", "-.", (0, (1, 1)), (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)))
APPROACH_COLOR, AWAY_COLOR = "#d62728", "#1f77b4"
"""Colours of approaching / moving-away motions (Fig. 3.14, 4.8)."""
_FIGURE_OF_CASE = {"TC1": "3.21", "TC2": "3.22", "TC3": "3.23", "TC4": "3.24", "TC5": "4.12",
                   "TC5-approach": "4.6", "TC5-computed": "4.13"}
TRACE_FIGURES = {f"{name.split('-')[0]}-v{v}" + name[len(name.split('-')[0]):]: figure
                 for name, figure in _FIGURE_OF_CASE.items() for v in range(3)}
"""Dissertation figure of the speed profiles of each traced env, every id version (``TC1-v2``,
``TC5-v1-approach``: the fair comparison, Fig. 4.6)."""
_TRACE_NAME = re.compile(r"^(?P<env>.+)__(?P<method>.+)__ep(?P<episode>\d+)\.csv$")


class MissingDataError(HRISafetyError, LookupError):
    """The data a figure needs is not in the evaluation folder."""


def method_color(method: str) -> str:
    """The colour of ``method`` in every figure (a fixed palette, unknown names hashed)."""
    if method in METHOD_ORDER:
        return _PALETTE[METHOD_ORDER.index(method)]
    return _PALETTE[zlib.crc32(method.encode()) % len(_PALETTE)]


def method_style(method: str, rank: int = 0, count: int = 1) -> dict[str, object]:
    """Line colour, dash pattern and width of ``method``; the ``rank``-th of ``count`` lines
    drawn on one axes gets a thinner line than those before it, so coinciding profiles stay
    visible."""
    index = METHOD_ORDER.index(method) if method in METHOD_ORDER else zlib.crc32(method.encode())
    return {"color": method_color(method), "ls": _DASHES[index % len(_DASHES)],
            "lw": 1.2 + 2.0 * (count - 1 - rank) / max(count - 1, 1)}


def ordered_methods(methods: Iterable[str]) -> list[str]:
    """Distinct ``methods`` in :data:`METHOD_ORDER`, unknown ones last, alphabetically."""
    names = set(methods)
    return ([m for m in METHOD_ORDER if m in names]
            + sorted(names.difference(METHOD_ORDER)))


def _natural(name: str) -> tuple:
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name))


def _save(fig: Figure, fig_dir: Path, stem: str) -> list[Path]:
    fig_dir.mkdir(parents=True, exist_ok=True)
    paths = [fig_dir / f"{stem}.{ext}" for ext in ("png", "svg")]
    with rc_context({"svg.hashsalt": "hri-safety-gym"}):   # reproducible SVG ids
        fig.savefig(paths[0], dpi=150)
        fig.savefig(paths[1], metadata={"Date": None})
    return paths


# --- data ---------------------------------------------------------------------------------------
def read_results(results_csv: Path) -> list[dict[str, str]]:
    """The rows of ``results.csv`` whose ``status`` is "ok" (all rows without that column)."""
    if not results_csv.exists():
        raise MissingDataError(f"no {results_csv}")
    with results_csv.open(newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r.get("status", "ok") == "ok"]
    if not rows:
        raise MissingDataError(f"{results_csv} has no successful episode")
    return rows


def _number(value: str | None) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return np.nan


def read_trace(path: Path) -> dict[str, np.ndarray]:
    """A per-step trace as columns: numeric columns as float arrays, ``phase`` as strings."""
    with Path(path).open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise MissingDataError(f"{path} has no steps")
    return {key: (np.array([r[key] for r in rows]) if key == "phase"
                  else np.array([_number(r[key]) for r in rows])) for key in rows[0]}


def find_traces(steps_dir: Path) -> dict[tuple[str, str], Path]:
    """``(env, method) -> trace`` of the lowest episode index in ``steps_dir``."""
    found: dict[tuple[str, str], tuple[int, Path]] = {}
    for path in sorted(steps_dir.glob("*.csv")) if steps_dir.is_dir() else ():
        match = _TRACE_NAME.match(path.name)
        if match:
            key, episode = (match["env"], match["method"]), int(match["episode"])
            if key not in found or episode < found[key][0]:
                found[key] = (episode, path)
    return {key: path for key, (_, path) in found.items()}


# --- analytic figures ---------------------------------------------------------------------------
def plot_avm_restriction(fig_dir: Path, params: AVMParams | None = None) -> list[Path]:
    """Fig. 3.6: AVM's f(d, theta) (eq. 3.1-3.3) with F_rec = 0.2, over clearance (m) and angle."""
    p = AVMParams() if params is None else params
    d = np.linspace(0.0, p.d_max + 0.1, 241)
    theta = np.linspace(0.0, np.pi, 181)
    f = restriction(d[None, :], theta[:, None], p.d_min, p.d_max, p.f_rec)
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax, ax2 = fig.subplots(1, 2, width_ratios=(1.15, 1))
    filled = ax.contourf(d, np.degrees(theta), f, levels=np.linspace(0, 1, 21), cmap="viridis")
    filled.set_rasterized(True)      # keeps the SVG small
    lines = ax.contour(d, np.degrees(theta), f, levels=[0.1, 0.2, 0.4, 0.6, 0.8], colors="w",
                       linewidths=0.8)
    ax.clabel(lines, fmt="%.1f", fontsize=8)
    fig.colorbar(filled, ax=ax, label="f (fraction of V_safe)")
    ax.set(xlabel="clearance d (m)", ylabel="angle theta (deg)  [0: toward, 180: away]",
           title="(a) f(d, theta)")
    for angle, style in ((0, "-"), (45, "--"), (90, "-."), (135, ":"), (180, "-")):
        ax2.plot(d, restriction(d, np.radians(angle), p.d_min, p.d_max, p.f_rec), style,
                 lw=1.6, label=f"theta = {angle} deg")
    _mark_thresholds(ax2, p)
    ax2.set(xlabel="clearance d (m)", ylabel="f (fraction of V_safe)", ylim=(-0.02, 1.05),
            title="(b) slices at fixed theta")
    ax2.legend(loc="lower right", fontsize=8)
    fig.suptitle(f"Fig. 3.6: AVM restriction f with F_rec = {p.f_rec}")
    return _save(fig, fig_dir, "fig3_6_avm_f")


def _mark_thresholds(ax: Axes, p: AVMParams) -> None:
    for x, name in ((p.d_min, "D_min"), (p.d_max, "D_max")):
        ax.axvline(x, color="0.5", lw=0.8, ls=":")
        ax.text(x, 1.0, f" {name}", color="0.4", fontsize=8, va="bottom")


def _point_state(clearance: float) -> SafetyState:
    """One robot point at the origin (identity Jacobian) and a point human at ``clearance`` m
    along +x, also given as the closest pair."""
    human = np.array([clearance, 0.0, 0.0])
    return SafetyState(np.zeros((1, 3)), np.eye(3)[None], np.repeat(human[None, None], 2, axis=1),
                       np.zeros(1), np.zeros((1, 2, 3)), closest_robot_point=np.zeros(3),
                       closest_human_point=human, closest_jacobian=np.eye(3),
                       closest_distance=clearance, closest_normal=np.array([1.0, 0.0, 0.0]))


def speed_limit(safety_filter: SafetyFilter, distances: np.ndarray, direction: float,
                v_safe: float) -> np.ndarray:
    """Allowed speed / V_safe of a point commanded at V_safe straight toward (``direction`` +1)
    or away from (-1) a motionless point human at each clearance of ``distances`` (m)."""
    command = np.array([direction * v_safe, 0.0, 0.0])
    return np.array([safety_filter.scale(_point_state(d), command, 0.02).scale
                     for d in distances])


def plot_method_restrictions(fig_dir: Path, params: AVMParams | None = None) -> list[Path]:
    """Fig. 3.14: each method's speed limit vs clearance when approaching and moving away,
    computed by the filters themselves on a single point pair."""
    p = AVMParams() if params is None else params
    d = np.linspace(0.002, p.d_max + 0.1, 161)   # d = 0 has no direction (theta undefined)
    panels = (("(a) M-1 (stop in workspace)", StopInWorkspaceFilter(p)),
              ("(b) M-2 (distance scaling)", DistanceScalingFilter(p)),
              ("(c) M-3 / M-4 (AVM)", AVMFilter(p, points="closest")))
    fig = Figure(figsize=(12, 3.8), layout="constrained")
    for ax, (title, filt) in zip(fig.subplots(1, 3, sharey=True), panels, strict=True):
        ax.plot(d, speed_limit(filt, d, 1.0, p.v_safe), color=APPROACH_COLOR, lw=2,
                label="approaching (theta = 0)")
        ax.plot(d, speed_limit(filt, d, -1.0, p.v_safe), color=AWAY_COLOR, lw=2, ls="--",
                label="moving away (theta = 180 deg)")
        _mark_thresholds(ax, p)
        ax.set(title=title, xlabel="clearance d (m)", ylim=(-0.03, 1.1))
    fig.axes[0].set_ylabel("allowed speed / V_safe")
    fig.axes[0].legend(loc="center left", fontsize=8)
    fig.suptitle(f"Fig. 3.14: speed restriction of the compared methods "
                 f"(V_safe = {p.v_safe} m/s)")
    return _save(fig, fig_dir, "fig3_14_restrictions")


def plot_danger_score(fig_dir: Path, params: SIParams | None = None,
                      stem: str = "fig4_3_4_danger_score") -> list[Path]:
    """Fig. 4.3 and 4.4: DS (eq. 4.1) over distance (m) and relative speed (m/s), case (ii)
    (approaching) and case (iii) (separating), with the calibration targets (the
    ``SIParams.figure_4_3()`` preset by default: the figures' own calibration)."""
    p = SIParams.figure_4_3() if params is None else params
    d = np.linspace(0.005, 0.8, 200)
    v = np.linspace(0.0, 1.0, 150)
    dd, vv = np.meshgrid(d, v)
    x_h = np.stack([dd, np.zeros_like(dd), np.zeros_like(dd)], axis=-1)
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for ax, sign, title, targets in ((axes[0], -1.0, "Fig. 4.3: case (ii), approaching",
                                      TARGETS_CASE_II),
                                     (axes[1], 1.0, "Fig. 4.4: case (iii), separating",
                                      TARGETS_CASE_III)):
        v_h = np.stack([sign * vv, np.zeros_like(vv), np.zeros_like(vv)], axis=-1)
        ds = danger_score(x_h, v_h, np.zeros(3), np.zeros(3), p)
        filled = ax.contourf(d, v, ds, levels=np.linspace(0, 1, 21), cmap="magma")
        filled.set_rasterized(True)
        lines = ax.contour(d, v, ds, levels=[0.1, 0.5, 0.8], colors="w", linewidths=0.9)
        ax.clabel(lines, fmt="DS=%.1f", fontsize=8)
        ax.plot([t[0] for t in targets], [CALIBRATION_SPEED] * 2, "o", mfc="none", mec="c",
                ms=10, mew=2, label=f"targets (DS {targets[0][1]}, {targets[1][1]})")
        ax.set(title=title, xlabel="distance d (m)")
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_ylabel("relative speed |v_rel| (m/s)")
    fig.colorbar(filled, ax=axes, label="danger score DS")
    fig.suptitle(f"Danger score vs distance and relative speed (m = {p.mass} kg, "
                 f"rho = {p.reliability})")
    return _save(fig, fig_dir, stem)


# --- figures from the traces --------------------------------------------------------------------
def _trace_figures(steps_dir: Path, fig_dir: Path, column: str, ylabel: str, what: str,
                   figure_of: dict[str, str], default_figure: str, stem: str,
                   human_column: str | None = None) -> list[Path]:
    """One figure per env: ``column`` over time, one line per method (and ``human_column`` of
    the first method's trace as a dashed line "human hand", where it is not all zero)."""
    by_env: dict[str, dict[str, Path]] = defaultdict(dict)
    for (env, method), path in find_traces(steps_dir).items():
        by_env[env][method] = path
    if not by_env:
        raise MissingDataError(f"no traces in {steps_dir}")
    paths: list[Path] = []
    for env in sorted(by_env, key=_natural):
        fig = Figure(figsize=(7.5, 4), layout="constrained")
        ax = fig.subplots()
        methods = ordered_methods(by_env[env])
        top = 0.0
        for rank, method in enumerate(methods):
            trace = read_trace(by_env[env][method])
            style = method_style(method, rank, len(methods))
            ax.plot(trace["time_s"], trace[column], label=method, **style)
            contacts = np.flatnonzero(trace.get("contact", np.zeros(1)) > 0)
            end = contacts[0] + 1 if contacts.size else len(trace[column])
            top = max(top, float(np.nanmax(trace[column][:end])))
            if contacts.size:
                ax.plot(trace["time_s"][end - 1], trace[column][end - 1], "x", ms=9, mew=2,
                        color=style["color"])
        first = read_trace(by_env[env][methods[0]])
        human = first.get(human_column) if human_column else None
        if human is not None and np.nanmax(np.abs(human)) > 0:
            ax.plot(first["time_s"], human, "--", color="0.35", lw=1.2, label="human hand")
            top = max(top, float(np.nanmax(human)))
        # after a contact the pushed robot's speed is meaningless: the axis ends above every
        # method's values up to its first contact (marked x)
        ax.set_ylim(-0.03 * max(top, 1e-3), 1.1 * max(top, 1e-3))
        ax.set(xlabel="time (s)", ylabel=ylabel,
               title=f"Fig. {figure_of.get(env, default_figure)} ({env}): {what}"
                     " (x: first contact)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        paths += _save(fig, fig_dir, f"{stem}_{env}")
    return paths


def plot_speed_profiles(steps_dir: Path, fig_dir: Path) -> list[Path]:
    """Fig. 3.21-3.24 (TC-1..TC-4) and 4.12 (TC-5): end-effector speed (m/s) over time per
    method, with the human's faster hand where it moves, one figure per env with traces."""
    return _trace_figures(steps_dir, fig_dir, "ee_speed_mps", "speed (m/s)",
                          "end-effector speed profiles", TRACE_FIGURES, "3.21-3.24/4.12",
                          "speed", human_column="human_hand_speed_mps")


def plot_scalers(steps_dir: Path, fig_dir: Path) -> list[Path]:
    """Fig. 4.13: the trajectory scaler s applied by each method over time, one figure per env."""
    return _trace_figures(steps_dir, fig_dir, "scale", "trajectory scaler s", "scalers", {},
                          "4.13", "scale")


def plot_withdrawal(steps_dir: Path, fig_dir: Path, methods: Sequence[str] = ("M-4+Withdrawal",
                                                                             "M-4")) -> list[Path]:
    """Fig. 3.29 (with Withdrawal) and 3.30 (AVM only): x (m) of the human point nearest to the
    end-effector and of the end-effector over time, per env traced with both methods."""
    traces = find_traces(steps_dir)
    envs = sorted({env for env, m in traces if m == methods[0]}
                  & {env for env, m in traces if m == methods[1]}, key=_natural)
    if not envs:
        raise MissingDataError(f"no env with traces of both {methods[0]} and {methods[1]}")
    paths: list[Path] = []
    for env in envs:
        fig = Figure(figsize=(11, 4), layout="constrained")
        for ax, method, label in zip(fig.subplots(1, 2, sharey=True), methods,
                                     ("Fig. 3.29: with Withdrawal", "Fig. 3.30: AVM only"),
                                     strict=True):
            trace = read_trace(traces[env, method])
            ax.plot(trace["time_s"], trace["human_x_m"], color="k", lw=1.6, label="human")
            ax.plot(trace["time_s"], trace["ee_x_m"], color=method_color(method), lw=1.6,
                    label=f"robot end-effector ({method})")
            ax.set(xlabel="time (s)", title=f"{label} ({env})")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.axes[0].set_ylabel("x position (m)")
        paths += _save(fig, fig_dir, f"withdrawal_x_{env}")
    return paths


def motion_regions(time: np.ndarray, clearance: np.ndarray, speed: np.ndarray,
                   moving_speed: float = 0.01) -> list[tuple[float, float, bool]]:
    """(start s, end s, approaching) of the maximal intervals where the end-effector moves
    faster than ``moving_speed`` (m/s), approaching when its clearance decreases."""
    approaching = np.gradient(clearance, time) < 0.0
    label = np.where(speed > moving_speed, np.where(approaching, 1, 2), 0)
    edges = np.flatnonzero(np.diff(label)) + 1
    return [(float(time[a]), float(time[min(b, len(time) - 1)]), label[a] == 1)
            for a, b in zip(np.r_[0, edges], np.r_[edges, len(time)], strict=True) if label[a]]


def plot_asymmetry(trace_path: Path | Sequence[Path], fig_dir: Path,
                   methods: Sequence[str] | None = None) -> list[Path]:
    """Fig. 4.8: end-effector speed (m/s) and scaler over time on the asymmetry motion (TC-5
    ``variant="asymmetry"``), approach intervals shaded red, moving-away ones blue.

    Args:
        trace_path: one trace or several (one per method; the regions come from the first).
        fig_dir: where to write ``fig4_8_asymmetry``.
        methods: legend names (default: parsed from the trace file names).
    """
    paths = [Path(trace_path)] if isinstance(trace_path, str | Path) else list(trace_path)
    if not paths or not all(p.exists() for p in paths):
        raise MissingDataError(f"no asymmetry trace in {[str(p) for p in paths]}")
    names = list(methods) if methods else [
        m["method"] if (m := _TRACE_NAME.match(p.name)) else p.stem for p in paths]
    traces = [read_trace(p) for p in paths]
    fig = Figure(figsize=(8, 5.5), layout="constrained")
    ax_speed, ax_scale = fig.subplots(2, 1, sharex=True)
    first = traces[0]
    for start, end, toward in motion_regions(first["time_s"], first["ee_clearance_m"],
                                             first["ee_speed_mps"]):
        for ax in (ax_speed, ax_scale):
            ax.axvspan(start, end, color=APPROACH_COLOR if toward else AWAY_COLOR, alpha=0.15,
                       lw=0)
    for rank, (name, trace) in enumerate(zip(names, traces, strict=True)):
        for ax, column in ((ax_speed, "ee_speed_mps"), (ax_scale, "scale")):
            ax.plot(trace["time_s"], trace[column], label=name,
                    **method_style(name, rank, len(names)))
    regions = [Line2D([], [], color=c, lw=8, alpha=0.3, label=text)
               for c, text in ((APPROACH_COLOR, "approaching"), (AWAY_COLOR, "moving away"))]
    ax_speed.legend(handles=ax_speed.get_legend_handles_labels()[0] + regions, fontsize=8)
    ax_speed.set(ylabel="end-effector speed (m/s)",
                 title="Fig. 4.8: asymmetry (motionless human, approach then move away)")
    ax_scale.set(xlabel="time (s)", ylabel="trajectory scaler s", ylim=(-0.03, 1.05))
    for ax in (ax_speed, ax_scale):
        ax.grid(alpha=0.3)
    return _save(fig, fig_dir, "fig4_8_asymmetry")


# --- figures from results.csv -------------------------------------------------------------------
def _env_rows(results_csv: Path, prefix: str) -> list[dict[str, str]]:
    rows = [r for r in read_results(results_csv) if r["env"].startswith(prefix)]
    if not rows:
        raise MissingDataError(f"no {prefix}* env in {results_csv}")
    return rows


def _truncated(row: dict[str, str]) -> bool:
    return str(row.get("truncated", "")).lower() in ("true", "1")


def plot_completion_times(results_csv: Path, fig_dir: Path, prefix: str = "Setup") -> list[Path]:
    """Fig. 3.25 / 3.27 / 4.14: task completion time (s), mean +- std over the episodes, per
    env whose name starts with ``prefix`` and method; hatched bars had truncated episodes (their
    time is the episode limit)."""
    rows = _env_rows(results_csv, prefix)
    times: dict[tuple[str, str], list[float]] = defaultdict(list)
    truncated: dict[tuple[str, str], bool] = defaultdict(bool)
    for r in rows:
        times[r["env"], r["method"]].append(_number(r["completion_time_s"]))
        truncated[r["env"], r["method"]] |= _truncated(r)
    envs = sorted({r["env"] for r in rows}, key=_natural)
    methods = ordered_methods(r["method"] for r in rows)
    width = 0.8 / len(methods)
    fig = Figure(figsize=(max(8.0, 0.35 * len(envs) * len(methods) + 2.5), 4.4),
                 layout="constrained")
    ax = fig.subplots()
    for j, method in enumerate(methods):
        offset = (j - (len(methods) - 1) / 2) * width
        present = [(i, env) for i, env in enumerate(envs) if (env, method) in times]
        for i, env in present:
            t = np.array(times[env, method])
            ax.bar(i + offset, t.mean(), width, yerr=t.std(), capsize=3, edgecolor="k", lw=0.4,
                   color=method_color(method), hatch="//" if truncated[env, method] else None,
                   label=method if (i, env) == present[0] else None)
    ax.set_xticks(np.arange(len(envs)), envs)
    ax.set(ylabel="task completion time (s)", xlabel="setup",
           title="Fig. 3.25/3.27/4.14: task completion time\n(mean +- std over episodes; lower "
                 "is better)")
    handles = ax.get_legend_handles_labels()[0]
    if any(truncated.values()):
        handles.append(Patch(facecolor="w", edgecolor="k", hatch="//",
                             label="truncated episodes"))
    ax.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, fig_dir, "completion_time")


def plot_safety_efficiency(results_csv: Path, fig_dir: Path, prefix: str = "Setup"
                           ) -> list[Path]:
    """Safety against efficiency per episode of the envs starting with ``prefix``: minimum
    human-robot distance (m) and peak solver force of robot-caused contacts (N; contacts the
    human causes are not the method's) against the completion time (s); colour = method,
    marker = env, hollow = truncated episode."""
    rows = _env_rows(results_csv, prefix)
    envs = sorted({r["env"] for r in rows}, key=_natural)
    methods = ordered_methods(r["method"] for r in rows)
    markers = "os^vD<>pPX*h"
    fig = Figure(figsize=(11, 4.4), layout="constrained")
    axes = fig.subplots(1, 2, sharex=True)
    for r in rows:
        color = method_color(r["method"])
        for ax, column in zip(axes, ("min_distance_m", "peak_robot_caused_force_n"), strict=True):
            ax.scatter(_number(r["completion_time_s"]), _number(r.get(column)), s=36, alpha=0.85,
                       marker=markers[envs.index(r["env"]) % len(markers)], edgecolor=color,
                       facecolor="none" if _truncated(r) else color, lw=1.2)
    method_handles = [Line2D([], [], ls="", marker="o", color=method_color(m), label=m)
                      for m in methods]
    env_handles = [Line2D([], [], ls="", marker=markers[k % len(markers)], color="0.4",
                          label=env) for k, env in enumerate(envs)]
    env_handles.append(Line2D([], [], ls="", marker="o", mfc="none", mec="0.4",
                              label="truncated"))
    axes[1].legend(handles=method_handles + env_handles, fontsize=8, loc="upper left",
                   bbox_to_anchor=(1.01, 1.0))
    axes[0].set(xlabel="task completion time (s)", ylabel="minimum distance (m)",
                title="(a) minimum distance (higher is safer)")
    axes[1].set(xlabel="task completion time (s)",
                ylabel="peak robot-caused contact force (N, solver)",
                title="(b) peak robot-caused contact force (lower is safer)")
    peak = max(np.nanmax([_number(r.get("peak_robot_caused_force_n")) for r in rows] + [0.0]), 1.0)
    axes[1].set_ylim(-0.05 * peak, 1.1 * peak)     # no negative forces when all are 0
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle("Safety vs efficiency per episode (lower left of (b), upper left of (a): "
                 "better)")
    return _save(fig, fig_dir, "safety_efficiency")


# --- everything ---------------------------------------------------------------------------------
def make_all(out_dir: Path) -> list[Path]:
    """Every figure the evaluation folder ``out_dir`` supports, into ``out_dir/figures``; those
    whose data is missing are skipped with a logged reason. Asymmetry traces (Fig. 4.8) are
    ``steps/*asymmetry*__<method>__ep<k>.csv``."""
    out_dir = Path(out_dir)
    fig_dir, steps, results = out_dir / "figures", out_dir / "steps", out_dir / "results.csv"
    asymmetry = {m: p for (env, m), p in find_traces(steps).items() if "asymmetry" in env}
    jobs = {
        "Fig. 3.6": lambda: plot_avm_restriction(fig_dir),
        "Fig. 3.14": lambda: plot_method_restrictions(fig_dir),
        "Fig. 4.3/4.4": lambda: plot_danger_score(fig_dir),
        "Fig. 3.21-3.24/4.12": lambda: plot_speed_profiles(steps, fig_dir),
        "Fig. 4.13": lambda: plot_scalers(steps, fig_dir),
        "Fig. 3.29/3.30": lambda: plot_withdrawal(steps, fig_dir),
        "Fig. 4.8": lambda: plot_asymmetry([asymmetry[m] for m in ordered_methods(asymmetry)],
                                           fig_dir),
        "Fig. 3.25/3.27/4.14": lambda: plot_completion_times(results, fig_dir),
        "safety-efficiency": lambda: plot_safety_efficiency(results, fig_dir),
    }
    written: list[Path] = []
    for name, job in jobs.items():
        try:
            written += job()
        except MissingDataError as err:
            logger.info("skipped %s: %s", name, err)
    return written
