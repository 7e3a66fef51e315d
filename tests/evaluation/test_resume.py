"""Resuming a results folder: a cut last row is dropped, rows of other settings are refused."""

from __future__ import annotations

import csv
import json

import pytest

from hri_safety_gym.errors import HRISafetyError
from hri_safety_gym.evaluation import runner
from hri_safety_gym.evaluation.resume import SETTINGS_FILE, complete_length

TC1 = "HRISafety/TC1-v2"


def _fake_episode(task: runner.EpisodeTask) -> dict:
    """A row without simulating: the error field holds a quote, a comma and a line end, so the
    file has quoted multi-line fields."""
    row = {k: "" for k in runner.ROW_FIELDS}
    row.update(env=task.name, method=task.method, episode=task.episode, seed=task.seed,
               human=task.human, sensor=task.sensor, status="ok",
               error=f'note "{task.episode}",\nsecond line', wall_time_s=0.5)
    return row


@pytest.fixture
def fake_episodes(monkeypatch):
    monkeypatch.setattr(runner, "run_episode", _fake_episode)


def _tasks(episodes: int = 4, **kwargs) -> list[runner.EpisodeTask]:
    return runner.plan([TC1], ["none"], episodes, 0, **kwargs)


def _rows(path) -> list[list[str]]:
    with path.open(newline="") as fh:
        return list(csv.reader(fh))


def test_complete_length_ends_at_the_last_line_feed_outside_quotes():
    data = b'a,b\r\n1,"x\r\ny"\r\n2,"p'
    assert complete_length(data) == data.index(b"2,")
    assert complete_length(data[:data.index(b"y")]) == len(b"a,b\r\n")   # cut inside quotes
    assert complete_length(b"a,b") == 0
    assert complete_length(data[:data.index(b"2,")]) == data.index(b"2,")


def test_a_cut_last_row_is_dropped_and_run_again_at_every_offset(tmp_path, fake_episodes,
                                                                 capsys):
    whole = tmp_path / "whole" / "results.csv"
    runner.run(_tasks(3), whole, progress=False)
    data = whole.read_bytes()
    header_end = data.index(b"\r\n") + 2
    third = data.rindex(b"TC1-v2,none,2")              # where the third row starts
    line_end = data.rindex(b"\r\n")
    between_rows = {header_end, third, len(data)}
    cuts = sorted(between_rows | {header_end - 5, third - 1, third + 1, third + 20, line_end,
                                  line_end + 1, data.index(b"second line", third)})
    for cut in cuts:
        out = tmp_path / f"cut{cut}" / "results.csv"
        out.parent.mkdir()
        out.write_bytes(data[:cut])
        (out.parent / SETTINGS_FILE).write_bytes((whole.parent / SETTINGS_FILE).read_bytes())
        capsys.readouterr()
        runner.run(_tasks(4), out, resume=True, progress=False)
        rows = _rows(out)
        assert rows[0] == list(runner.ROW_FIELDS), cut
        assert all(len(r) == len(runner.ROW_FIELDS) for r in rows), cut
        assert sorted(r[2] for r in rows[1:]) == ["0", "1", "2", "3"], cut   # none glued, none lost
        assert all(r[-1] == f'note "{r[2]}",\nsecond line' for r in rows[1:]), cut
        err = capsys.readouterr().err
        assert ("dropped its cut last row" in err) == (cut not in between_rows), (cut, err)


def test_resuming_with_the_same_settings_skips_what_is_done(tmp_path, fake_episodes):
    out = tmp_path / "results.csv"
    assert len(runner.run(_tasks(2), out, progress=False)) == 2
    assert len(runner.run(_tasks(3), out, resume=True, progress=False)) == 1
    recorded = json.loads((tmp_path / SETTINGS_FILE).read_text())["tasks"]
    assert [t["episode"] for t in recorded] == [0, 1, 2]
    assert recorded[0]["settings"]["sensor"] == "suit"


@pytest.mark.parametrize("change, setting", [
    ({"sensor": "depth"}, "sensor is 'suit' in the results, 'depth' in this run"),
    ({"human": "stochastic", "envs": ["HRISafety/Setup1-v2"]}, "human is 'scripted'"),
    ({"fast_forward": False}, "fast_forward is True in the results, False in this run"),
    ({"controller": "mod:fn"}, "controller is None in the results, 'mod:fn' in this run"),
    ({"env_kwargs": {"max_episode_seconds": 2.0}}, "env_kwargs is {} in the results"),
])
def test_resuming_with_other_settings_is_refused_naming_the_setting(tmp_path, fake_episodes,
                                                                    change, setting):
    out = tmp_path / "results.csv"
    runner.run(_tasks(2), out, progress=False)
    before = out.read_bytes(), (tmp_path / SETTINGS_FILE).read_bytes()
    envs = change.pop("envs", [TC1])
    tasks = runner.plan(envs, ["none"], 2, 0, reference_without_human=False, **change)
    with pytest.raises(HRISafetyError, match="cannot resume") as err:
        runner.run(tasks, out, resume=True, progress=False)
    assert setting in str(err.value)
    assert (out.read_bytes(), (tmp_path / SETTINGS_FILE).read_bytes()) == before


def test_a_new_si_params_file_content_is_another_setting(tmp_path, fake_episodes):
    from hri_safety_gym.evaluation.fair import save_si_params
    from hri_safety_gym.safety import SIParams

    si = save_si_params(tmp_path / "si.json", SIParams(), -0.8)
    out = tmp_path / "run" / "results.csv"
    runner.run(_tasks(1, si_params=str(si)), out, progress=False)
    save_si_params(si, SIParams(horizon=0.3), -0.8)          # same path, other parameters
    with pytest.raises(HRISafetyError, match="si_params_sha256 is '"):
        runner.run(_tasks(1, si_params=str(si)), out, resume=True, progress=False)


def test_added_tasks_of_other_shared_settings_are_refused(tmp_path, fake_episodes):
    out = tmp_path / "results.csv"
    runner.run(runner.plan([TC1], ["none"], 1, 0), out, progress=False)
    more = runner.plan(["HRISafety/TC2-v2"], ["none"], 1, 0, sensor="depth")
    with pytest.raises(HRISafetyError, match="a setting all its tasks share differs: sensor"):
        runner.run(more, out, resume=True, progress=False)
    runner.run(runner.plan(["HRISafety/TC2-v2"], ["none"], 1, 0), out, resume=True,
               progress=False)
    assert [r[0] for r in _rows(out)[1:]] == ["TC1-v2", "TC2-v2"]


def test_rows_without_recorded_settings_are_refused(tmp_path, fake_episodes):
    out = tmp_path / "results.csv"
    runner.run(_tasks(1), out, progress=False)
    (tmp_path / SETTINGS_FILE).unlink()
    with pytest.raises(HRISafetyError, match=r"have no settings in settings\.json"):
        runner.run(_tasks(1), out, resume=True, progress=False)
