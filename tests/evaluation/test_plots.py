"""The figures of an evaluation folder (``evaluation.plots``) on a tiny synthetic folder."""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import numpy as np
import pytest

from hri_safety_gym.evaluation import plots

TRACE_COLUMNS = ("time_s", "ee_speed_mps", "min_distance_m", "ee_clearance_m", "scale", "contact",
                 "contact_force_n", "ee_x_m", "ee_y_m", "ee_z_m", "human_x_m", "human_y_m",
                 "human_z_m", "phase")
RESULT_COLUMNS = ("env", "method", "episode", "seed", "human", "sensor", "completion_time_s",
                  "placements_done", "truncated", "contacts", "contacts_robot_caused",
                  "peak_contact_force_n", "contact_region", "iso_limit_exceeded",
                  "min_distance_m", "time_too_close_s", "time_close_s", "mean_scale",
                  "time_stopped_s", "wall_time_s", "status", "error")
ANALYTIC = ("fig3_6_avm_f", "fig3_14_restrictions", "fig4_3_4_danger_score")


def write_results(path: Path) -> None:
    rows = []
    for env in ("Setup1-v1", "Setup2-v1"):
        for method in ("M-3", "M-4", "GVM-SI"):
            for episode in range(2):
                rows.append({"env": env, "method": method, "episode": episode, "seed": episode,
                             "human": "stochastic", "sensor": "suit",
                             "completion_time_s": 20.0 + 3 * episode + len(method),
                             "truncated": method == "GVM-SI" and episode == 1,
                             "peak_contact_force_n": 0.5 * episode,
                             "min_distance_m": 0.05 + 0.01 * episode, "status": "ok"})
    rows.append({"env": "Setup1-v1", "method": "M-4", "episode": 2, "status": "failed",
                 "error": "RuntimeError: boom"})
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=RESULT_COLUMNS, restval="")
        writer.writeheader()
        writer.writerows(rows)


def write_trace(path: Path, retreat: float) -> None:
    """A 3 s trace: the end-effector approaches a still human at x = 0.5 m and goes back."""
    t = np.arange(1, 151) * 0.02
    x = 0.2 + 0.2 * np.sin(np.pi * t / 3.0) * (1.0 - retreat * (t > 1.5))
    speed = np.abs(np.gradient(x, t))
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(TRACE_COLUMNS)
        for row in zip(t, speed, 0.5 - x, 0.5 - x, np.clip((0.5 - x) / 0.3, 0, 1), 0 * t,
                       0 * t, x, 0 * t, 0 * t + 1.0, 0 * t + 0.5, 0 * t, 0 * t + 1.0,
                       ["" if ti < 1.5 else "withdraw" for ti in t], strict=True):
            writer.writerow(row)


@pytest.fixture
def evaluation(tmp_path: Path) -> Path:
    write_results(tmp_path / "results.csv")
    (tmp_path / "steps").mkdir()
    write_trace(tmp_path / "steps" / "TC1-v1__M-4__ep0.csv", retreat=0.0)
    write_trace(tmp_path / "steps" / "TC1-v1__M-4+Withdrawal__ep0.csv", retreat=0.5)
    return tmp_path


def assert_written(paths: list[Path], stems: tuple[str, ...]) -> None:
    names = {p.name for p in paths}
    for stem in stems:
        for ext in ("png", "svg"):
            assert f"{stem}.{ext}" in names
    for path in paths:
        assert path.stat().st_size > 1000, path


def test_make_all_writes_every_supported_figure_and_skips_the_asymmetry(evaluation, caplog):
    with caplog.at_level(logging.INFO, logger="hri_safety_gym.evaluation.plots"):
        paths = plots.make_all(evaluation)
    assert_written(paths, (*ANALYTIC, "speed_TC1-v1", "scale_TC1-v1", "withdrawal_x_TC1-v1",
                           "completion_time", "safety_efficiency"))
    assert all(p.parent == evaluation / "figures" for p in paths)
    assert "fig4_8_asymmetry.png" not in {p.name for p in paths}
    assert "skipped Fig. 4.8" in caplog.text


def test_make_all_on_an_empty_folder_makes_the_analytic_figures_only(tmp_path, caplog):
    with caplog.at_level(logging.INFO, logger="hri_safety_gym.evaluation.plots"):
        paths = plots.make_all(tmp_path)
    assert_written(paths, ANALYTIC)
    assert len(paths) == 2 * len(ANALYTIC)
    for name in ("Fig. 3.21-3.24/4.12", "Fig. 3.29/3.30", "Fig. 3.25/3.27/4.14",
                 "safety-efficiency"):
        assert f"skipped {name}" in caplog.text


def test_asymmetry_figure_from_a_trace_path(evaluation):
    trace = evaluation / "steps" / "TC1-v1__M-4__ep0.csv"
    assert_written(plots.plot_asymmetry(trace, evaluation / "figs"), ("fig4_8_asymmetry",))
    with pytest.raises(plots.MissingDataError):
        plots.plot_asymmetry(evaluation / "missing.csv", evaluation / "figs")


def test_motion_regions_split_approach_and_moving_away():
    t = np.arange(100) * 0.02
    clearance = 0.3 - 0.1 * np.sin(np.pi * t / t[-1])
    regions = plots.motion_regions(t, clearance, np.abs(np.gradient(clearance, t)))
    assert [toward for *_, toward in regions] == [True, False]
    assert regions[0][1] == pytest.approx(1.0, abs=0.05)


def test_completion_times_need_setup_rows(evaluation):
    with pytest.raises(plots.MissingDataError):
        plots.plot_completion_times(evaluation / "results.csv", evaluation, prefix="TC")


def test_method_colours_are_fixed_and_distinct():
    known = [plots.method_color(m) for m in plots.METHOD_ORDER]
    assert len(set(known)) == len(known)
    assert plots.method_color("my-method") == plots.method_color("my-method")
    assert plots.ordered_methods(["zeta", "M-4", "none"]) == ["none", "M-4", "zeta"]
