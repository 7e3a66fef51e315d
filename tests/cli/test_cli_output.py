"""What the command line says: its help, the phases of a run, the settings a re-plot keeps,
Gymnasium's warnings in plain text and a one-line hint for a render backend MuJoCo refuses."""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import shutil
import subprocess
import sys

import pytest

from hri_safety_gym import _render_backend
from hri_safety_gym.cli import DESCRIPTION, build_parser, main
from hri_safety_gym.envs import latest_id
from hri_safety_gym.errors import HRISafetyError


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def test_no_arguments_prints_the_help_and_runs_nothing(capsys, monkeypatch):
    from hri_safety_gym.evaluation import runner

    def no_run(*_, **__):
        raise AssertionError("an episode ran")
    monkeypatch.setattr(runner, "run", no_run)
    assert main([]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: hri-safety-gym") and "evaluate" in out


def test_the_description_is_whole_sentences(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    help_text = " ".join(capsys.readouterr().out.split())
    assert DESCRIPTION.endswith(".") and DESCRIPTION in help_text


def test_every_option_of_every_command_states_its_default():
    missing = []
    for name, parser in _subcommands().items():
        parser.format_help()   # every %(default)s formats
        for action in parser._actions:
            if action.option_strings and not isinstance(action, argparse._HelpAction) \
                    and "default" not in (action.help or ""):
                missing.append(f"{name} {action.option_strings[0]}")
            if not action.option_strings and not action.help:
                missing.append(f"{name} {action.dest} (positional, no help)")
    assert not missing, missing


def test_train_defaults_to_the_latest_setup():
    train = _subcommands()["train"]
    assert train.get_default("env") == latest_id("Setup1")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A one-episode evaluation (TC-1, no method) without ``--quiet``, without its figures; its
    folder and what it wrote on stderr."""
    from hri_safety_gym.evaluation import plots

    out = tmp_path_factory.mktemp("run") / "run"
    err = io.StringIO()
    with pytest.MonkeyPatch.context() as patch, contextlib.redirect_stderr(err):
        patch.setattr(plots, "make_all", lambda _: [])
        assert main(["evaluate", "--envs", "TC1", "--methods", "none", "--workers", "1",
                     "--out", str(out)]) == 0
    return out, err.getvalue()


def test_evaluate_says_what_it_does_before_and_after_the_progress_bar(run_dir):
    _, err = run_dir
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines[0] == "checking the layouts of 1 env..."
    assert lines[-1].startswith("drawing the figures into ") and lines[-1].endswith("...")
    assert any("episodes" in line for line in lines[1:-1])   # the progress bar in between


@pytest.mark.parametrize("quiet", [False, True])
def test_quiet_says_nothing_of_the_phases(quiet, tmp_path, capsys, monkeypatch):
    from hri_safety_gym.cli import evaluate
    from hri_safety_gym.evaluation import runner

    def stop(*_, **__):
        raise HRISafetyError("stopped before the episodes")
    monkeypatch.setattr(evaluate, "_layout_warnings", lambda _: [])
    monkeypatch.setattr(runner, "run", stop)
    args = ["evaluate", "--envs", "TC1", "--out", str(tmp_path / "o")]
    assert main([*args, "--quiet"] if quiet else args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    phases = [] if quiet else ["checking the layouts of 1 env..."]
    assert err == [*phases, "hri-safety-gym: stopped before the episodes"]


def _settings_line(folder) -> str:
    return re.search(r"Settings: .*", (folder / "report.md").read_text()).group(0)


def test_plot_keeps_the_run_settings(run_dir, tmp_path, monkeypatch):
    from hri_safety_gym.evaluation import plots

    monkeypatch.setattr(plots, "make_all", lambda _: [])
    folder = tmp_path / "run"
    shutil.copytree(run_dir[0], folder)
    before = _settings_line(folder)
    assert "envs=TC1, methods=none, episodes=1" in before and "invalid layouts=none" in before
    assert main(["plot", str(folder)]) == 0
    assert _settings_line(folder) == before
    # without a report (a run stopped before writing it): the tasks' settings.json
    (folder / "report.md").unlink()
    assert main(["plot", str(folder)]) == 0
    line = _settings_line(folder)
    assert f"envs={latest_id('TC1').split('/')[1]}, methods=none, episodes=1" in line
    assert "human=scripted, sensor=suit" in line and "re-plotted" not in line


def test_check_prints_gymnasium_warnings_without_colour_codes(capsys):
    assert main(["check", "TC3"]) == 0
    captured = capsys.readouterr()
    assert "check_env, seeded determinism and pickling OK" in captured.out
    err = captured.err
    assert "\x1b" not in err
    assert err and all(line.startswith("warning: ") and "WARN:" not in line
                       for line in err.strip().splitlines())


def test_a_render_backend_mujoco_refuses_is_one_line_naming_the_valid_ones(tmp_path):
    env = {**os.environ, "MUJOCO_GL": "bogus"}
    done = subprocess.run([sys.executable, "-m", "hri_safety_gym", "record", "TC1", "--out",
                           str(tmp_path / "x.gif")], capture_output=True, text=True, env=env)
    assert done.returncode == 2
    err = done.stderr.strip().splitlines()
    assert len(err) == 1, done.stderr
    assert "MUJOCO_GL='bogus'" in err[0] and "egl, osmesa, glfw" in err[0]
    assert not (tmp_path / "x.gif").exists()


def test_other_runtime_errors_are_not_taken_for_a_render_backend():
    assert _render_backend.invalid_backend_hint(RuntimeError("solver diverged")) is None
    assert _render_backend.invalid_backend_hint(ValueError("MUJOCO_GL")) is None
