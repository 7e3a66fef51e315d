"""The command line, in-process through ``main([...])``."""

from __future__ import annotations

import csv

import pytest

from hri_safety_gym.cli import expand_envs, main
from hri_safety_gym.envs import latest_id
from hri_safety_gym.evaluation.runner import ROW_FIELDS, TRACE_FIELDS

TINY = ["--envs", "TC1,TC5", "--methods", "none,M-4", "--episodes", "1", "--workers", "1",
        "--quiet"]


def _rows(path):
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_evaluate_writes_results_traces_and_report(tmp_path):
    out = tmp_path / "run"
    assert main(["evaluate", *TINY, "--out", str(out)]) == 0
    with (out / "results.csv").open(newline="") as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == ROW_FIELDS
    rows = _rows(out / "results.csv")
    assert all(r["status"] == "ok" for r in rows)
    # with TC-5 come the GVM-SI experiments on its layout (for the methods among M-4, GVM-SI)
    tc1, tc5 = (latest_id(name).split("/")[1] for name in ("TC1", "TC5"))
    assert {(r["env"], r["method"]) for r in rows} == {
        (tc1, "none"), (tc1, "M-4"), (tc5, "none"), (tc5, "M-4"),
        (f"{tc5}-approach", "M-4"), (f"{tc5}-asymmetry", "M-4"), (f"{tc5}-computed", "M-4")}
    traces = sorted((out / "steps").glob("*.csv"))
    assert len(traces) == 7
    with traces[0].open(newline="") as fh:
        assert tuple(next(csv.reader(fh))) == TRACE_FIELDS
    # Fig. 4.12's human hand: still in TC-1, moving in TC-5 (v2) from 0.5 s to 1.5 s
    tc1_trace = _rows(out / "steps" / f"{tc1}__M-4__ep0.csv")
    assert all(float(r["human_hand_speed_mps"]) == 0.0 for r in tc1_trace)
    tc5_trace = [(float(r["time_s"]), float(r["human_hand_speed_mps"]))
                 for r in _rows(out / "steps" / f"{tc5}__M-4__ep0.csv")]
    assert max(v for t, v in tc5_trace if t < 0.45) < 1e-9
    assert max(v for t, v in tc5_trace if 0.8 < t < 1.2) > 0.3
    report = (out / "report.md").read_text()
    assert f"## {tc1}" in report and "| M-4 |" in report
    for figure in (out / "figures").glob("*.png") if (out / "figures").exists() else ():
        assert figure.stat().st_size > 0


def test_resume_skips_finished_episodes(tmp_path):
    out = tmp_path / "run"
    assert main(["evaluate", "--envs", "TC1", "--methods", "none", "--workers", "1", "--quiet",
                 "--out", str(out)]) == 0
    first = _rows(out / "results.csv")
    assert main(["evaluate", "--envs", "TC1", "--methods", "none,M-4", "--workers", "1",
                 "--quiet", "--out", str(out), "--resume"]) == 0
    rows = _rows(out / "results.csv")
    assert [r["method"] for r in rows] == ["none", "M-4"]
    assert rows[0] == first[0]


def test_resume_refuses_other_settings_naming_the_one_that_differs(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["evaluate", "--envs", "TC1", "--methods", "none", "--workers", "1", "--quiet",
            "--out", str(out)]
    assert main(args) == 0
    before = (out / "results.csv").read_bytes()
    capsys.readouterr()
    assert main([*args, "--resume", "--sensor", "depth"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot resume" in err[0]
    assert "sensor is 'suit' in the results, 'depth' in this run" in err[0]
    assert (out / "results.csv").read_bytes() == before


def test_resume_refuses_a_results_file_of_other_columns(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "results.csv").write_text("env,method,episode,seed\nTC1-v1,none,0,0\n")
    assert main(["evaluate", "--envs", "TC1", "--methods", "none", "--workers", "1", "--quiet",
                 "--out", str(out), "--resume"]) != 0
    assert "cannot resume" in capsys.readouterr().err
    assert (out / "results.csv").read_text().count("\n") == 2  # untouched


@pytest.mark.parametrize("text, message", [
    ('{"threshold": -0.8, "si_params": {"horizn": 0.4}}',
     "unknown key si_params.horizn; accepted keys of si_params are horizon, n_samples"),
    ('{"threshold": -0.8, ', "not valid JSON (Expecting property name enclosed in double "
                             "quotes at line 1 column 21)"),
])
def test_a_bad_si_params_file_stops_evaluate_before_any_episode(tmp_path, capsys, text,
                                                                message):
    bad = tmp_path / "si.json"
    bad.write_text(text)
    out = tmp_path / "run"
    assert main(["evaluate", "--envs", "TC1", "--methods", "GVM-SI", "--workers", "1",
                 "--quiet", "--si-params", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"hri-safety-gym: --si-params {bad}: ")
    assert message in err[0]
    assert not out.exists()


def test_the_runner_checks_si_params_before_any_episode(tmp_path):
    from hri_safety_gym.errors import ParameterError
    from hri_safety_gym.evaluation import runner

    bad = tmp_path / "si.json"
    bad.write_text('{"threshold": -0.8, "si_params": {"horizn": 0.4}}')
    tasks = runner.plan(["HRISafety/TC1-v1"], ["GVM-SI"], 1, 0, si_params=str(bad))
    with pytest.raises(ParameterError, match="horizn"):
        runner.run(tasks, tmp_path / "out" / "results.csv", progress=False)
    assert not (tmp_path / "out").exists()


def test_a_crashed_episode_is_recorded_and_the_run_goes_on(tmp_path):
    from hri_safety_gym.evaluation import runner

    tasks = runner.plan(["HRISafety/TC1-v1"], ["none"], 1, 0)
    broken = runner.EpisodeTask("HRISafety/TC1-v1", "none", 1, 1,
                                env_kwargs={"control_dt": 0.003})
    rows = runner.run([*tasks, broken], tmp_path / "results.csv", progress=False)
    statuses = sorted(r["status"] for r in rows)
    assert statuses == ["failed", "ok"]
    failed = next(r for r in rows if r["status"] == "failed")
    assert "control_dt" in failed["error"]
    assert len(_rows(tmp_path / "results.csv")) == 2


@pytest.mark.slow
def test_ray_backend_gives_the_local_rows(tmp_path):
    pytest.importorskip("ray")
    args = ["--envs", "TC2", "--methods", "none,M-3", "--quiet"]
    assert main(["evaluate", *args, "--workers", "1", "--out", str(tmp_path / "local")]) == 0
    assert main(["evaluate", *args, "--backend", "ray", "--out", str(tmp_path / "ray")]) == 0
    keep = [k for k in ROW_FIELDS if k != "wall_time_s"]

    def table(name):
        return sorted(tuple(r[k] for k in keep) for r in _rows(tmp_path / name / "results.csv"))

    assert table("local") == table("ray")


def test_unreachable_ray_address_is_one_clear_line(tmp_path, capsys):
    pytest.importorskip("ray")
    code = main(["evaluate", "--envs", "TC1", "--methods", "none", "--backend", "ray",
                 "--address", "127.0.0.1:1", "--quiet", "--out", str(tmp_path / "x")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Ray" in err[0]


@pytest.mark.parametrize("args, message", [
    (["evaluate", "--envs", "Setup9"], "unknown env"),
    (["evaluate", "--methods", "M-9"], "unknown method"),
    (["evaluate", "--episodes", "0"], "--episodes"),
    (["evaluate", "--backend", "slurm"], "backend"),
    (["plot", "/nonexistent"], "no results.csv"),
    (["record", "TC1", "--out", "x.avi"], ".gif or .mp4"),
])
def test_errors_exit_non_zero_with_one_line(args, message, capsys, tmp_path):
    assert main([*args, "--out", str(tmp_path / "o")] if args[0] == "evaluate" else args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_list(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert latest_id("Setup1") in out and "GVM-SI" in out and "stochastic" in out


def test_record_writes_a_gif_that_plays_in_real_time(tmp_path):
    from PIL import Image

    out = tmp_path / "tc1.gif"
    assert main(["record", "TC1", "--method", "M-4", "--seconds", "0.5", "--fps", "15",
                 "--width", "96", "--height", "72", "--out", str(out)]) == 0
    # 50 control steps per second (metadata["render_fps"]): 9 frames, one every 3 steps, shown
    # 60 ms each (Pillow merges equal frames and adds their durations)
    durations = []
    with Image.open(out) as gif:
        for index in range(gif.n_frames):
            gif.seek(index)
            durations.append(gif.info["duration"])
    assert sum(durations) == 9 * 60 and all(d % 60 == 0 for d in durations)


def test_env_ranges_expand():
    assert expand_envs("Setup1-3,TC6") == [latest_id(n) for n in ("Setup1", "Setup2", "Setup3",
                                                                  "TC6")]
    assert expand_envs("Setup1-2-v1") == ["HRISafety/Setup1-v1", "HRISafety/Setup2-v1"]
