"""The CLI rejects unknown choices and malformed numbers before running anything."""

from __future__ import annotations

import pytest

from hri_safety_gym import cli
from hri_safety_gym.cli import main
from hri_safety_gym.envs.human.factory import HUMAN_KINDS


def test_the_cli_choices_are_the_envs():
    assert set(cli.EVALUATE_HUMANS) <= set(HUMAN_KINDS) and "replay" not in cli.EVALUATE_HUMANS


@pytest.mark.parametrize("args, message", [
    (["evaluate", "--human", "foo"], "argument --human: invalid choice: 'foo' (choose from "
                                     "'scripted', 'stochastic')"),
    (["evaluate", "--human", "replay"], "argument --human: invalid choice"),
    (["evaluate", "--sensor", "lidar"], "argument --sensor: invalid choice: 'lidar'"),
    (["evaluate", "--backend", "slurm"], "argument --backend: invalid choice"),
    (["evaluate", "--episodes", "two"], "argument --episodes: must be an int, got 'two'"),
    (["evaluate", "--episodes", "0"], "argument --episodes: must be >= 1"),
    (["evaluate", "--workers", "-3"], "argument --workers: must be >= 1"),
    (["--human", "foo"], "evaluate: argument --human"),   # evaluate is the default command
    (["record", "TC1", "--fps", "0"], "argument --fps: must be > 0"),
    (["record", "TC1", "--seconds", "nan"], "argument --seconds: must be > 0"),
    (["record", "TC1", "--width", "wide"], "argument --width: must be an int"),
    (["smoke", "--seeds", "a,b"], "argument --seeds: must be a comma list of ints"),
    (["smoke", "--seeds", ","], "argument --seeds: must name at least one seed"),
    (["smoke", "--max-contacts", "-1"], "argument --max-contacts: must be >= 0"),
    (["smoke", "--max-slowdown", "x"], "argument --max-slowdown: must be a number"),
    (["smoke", "--method", "M-9"], "unknown method 'M-9'"),
    (["stresss"], "argument command: invalid choice: 'stresss'"),
])
def test_bad_choices_exit_2_with_one_line_before_running(args, message, capsys, tmp_path,
                                                         monkeypatch):
    from hri_safety_gym.evaluation import runner

    def no_run(*_, **__):
        raise AssertionError("an episode ran")
    monkeypatch.setattr(runner, "run", no_run)
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "o"
    argv = [*args, "--out", str(out)] if args[0] in ("evaluate", "--human") else args
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("hri-safety-gym: ") and message in err[0]
    assert not out.exists() and not list(tmp_path.iterdir())


def test_train_rejects_an_unknown_human(capsys):
    pytest.importorskip("stable_baselines3")
    assert main(["train", "--human", "robot"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "argument --human: invalid choice: 'robot'" in err[0]


def test_help_still_exits_0(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--help"])
    assert exit_.value.code == 0
    assert "{scripted,stochastic}" in capsys.readouterr().out
