"""A user's own filters and controller (``examples/custom_method``, a package outside the library)
run with every command, named by spec, by entry point and by a registered name, from the
package's folder without ``PYTHONPATH`` (the current directory is importable)."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import hri_safety_gym
from hri_safety_gym import methods
from hri_safety_gym.cli import main
from hri_safety_gym.methods import ENTRY_POINT_GROUP
from hri_safety_gym.specs import import_spec

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "custom_method"


@pytest.fixture
def in_example(monkeypatch: pytest.MonkeyPatch) -> Path:
    """The example's folder as the current directory, ``sys.path`` as an installed console
    script has it (without the current directory), both restored afterwards."""
    monkeypatch.chdir(EXAMPLE)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(EXAMPLE))])
    monkeypatch.delitem(sys.modules, "my_filters", raising=False)
    yield EXAMPLE
    sys.modules.pop("my_filters", None)


def _rows(path: Path) -> dict[str, dict[str, str]]:
    with path.open(newline="") as fh:
        return {row["method"]: row for row in csv.DictReader(fh)}


def test_every_command_runs_the_example_by_spec(in_example, tmp_path, capsys):
    out = tmp_path / "evaluate"
    assert main(["evaluate", "--envs", "TC1", "--methods",
                 "M-4,my_filters:Half,my_filters:StopWithin", "--workers", "2", "--quiet",
                 "--out", str(out)]) == 0
    rows = _rows(out / "results.csv")           # the pool's workers resolved the specs
    assert {r["status"] for r in rows.values()} == {"ok"}
    assert int(rows["M-4"]["contacts_robot_caused"]) == 0
    assert int(rows["my_filters:Half"]["contacts_robot_caused"]) > 0
    assert float(rows["my_filters:Half"]["mean_scale"]) == pytest.approx(0.5)
    assert int(rows["my_filters:StopWithin"]["contacts_robot_caused"]) == 0
    assert "my_filters:Half" in (out / "report.md").read_text()

    assert main(["smoke", "--method", "my_filters:Half", "--envs", "TC1"]) == 1
    assert "robot-caused contact steps" in capsys.readouterr().err
    assert main(["smoke", "--method", "my_filters:StopWithin", "--controller",
                 "my_filters:reach", "--envs", "TC1"]) == 0

    stress = tmp_path / "stress"
    assert main(["stress", "--envs", "Setup1", "--rates", "30", "--seeds", "1", "--seconds", "2",
                 "--methods", "my_filters:Half", "--controller", "my_filters:reach",
                 "--workers", "1", "--quiet", "--out", str(stress)]) == 0
    assert _rows(stress / "results.csv")["my_filters:Half"]["status"] == "ok"

    falsify = tmp_path / "falsify"
    assert main(["falsify", "--envs", "TC1", "--methods", "my_filters:StopWithin",
                 "--method-kwargs", "distance=0.1", "--budget", "4", "--seconds", "2",
                 "--workers", "1", "--no-gif", "--quiet", "--out", str(falsify)]) == 0
    saved = [json.loads(p.read_text()) for p in (falsify / "motions").glob("*.json")]
    assert saved and {s["method"] for s in saved} == {"my_filters:StopWithin"}
    assert {s["method_kwargs"]["distance"] for s in saved} == {0.1}
    capsys.readouterr()
    assert main(["smoke", "--motions", str(falsify)]) == 0   # replayed as found, kwargs too
    assert "smoke: passed" in capsys.readouterr().out


def test_the_example_by_entry_point_and_by_registered_name(in_example, tmp_path,
                                                           monkeypatch, capsys):
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    points = project["entry-points"][ENTRY_POINT_GROUP]
    dist = tmp_path / "site" / f"{project['name'].replace('-', '_')}-0.1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {project['name']}\n"
                                   "Version: 0.1.0\n")
    (dist / "entry_points.txt").write_text(
        f"[{ENTRY_POINT_GROUP}]\n" + "".join(f"{k} = {v}\n" for k, v in points.items()))
    monkeypatch.syspath_prepend(str(dist.parent))      # as if 'pip install -e .' had run
    monkeypatch.setattr(methods, "_REGISTERED", {})     # this test's registrations only
    hri_safety_gym.register_method("half-registered", import_spec("my_filters:Half", "method"))

    assert main(["list"]) == 0
    listed = capsys.readouterr().out.split("methods:")[1].splitlines()[0].split()
    assert {"half", "stop-within", "half-registered"} <= set(listed)
    out = tmp_path / "evaluate"
    assert main(["evaluate", "--envs", "TC1", "--methods", "stop-within,half-registered",
                 "--workers", "1", "--quiet", "--out", str(out)]) == 0
    rows = _rows(out / "results.csv")
    assert int(rows["stop-within"]["contacts_robot_caused"]) == 0
    assert int(rows["half-registered"]["contacts_robot_caused"]) > 0


def test_the_command_finds_the_example_without_pythonpath(tmp_path):
    """Run as the installed ``hri-safety-gym`` script runs: from a script elsewhere (so no
    current directory on ``sys.path``), the library alone on ``PYTHONPATH`` (where an install
    would put it)."""
    script = tmp_path / "bin" / "hri-safety-gym"
    script.parent.mkdir()
    script.write_text("import sys\nfrom hri_safety_gym.cli import main\nsys.exit(main())\n")
    env = {**os.environ, "PYTHONPATH": str(Path(hri_safety_gym.__file__).parents[1])}
    gif = tmp_path / "half.gif"
    done = subprocess.run(
        [sys.executable, str(script), "record", "TC1", "--method", "my_filters:Half",
         "--controller", "my_filters:reach", "--seconds", "0.2", "--width", "32", "--height",
         "24", "--out", str(gif)],
        cwd=EXAMPLE, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert gif.stat().st_size > 0


def test_train_inside_the_example_filter(in_example, tmp_path):
    pytest.importorskip("stable_baselines3")
    assert main(["train", "--filter", "my_filters:StopWithin", "--timesteps", "64",
                 "--n-envs", "1", "--n-placements", "1", "--episode-seconds", "1",
                 "--checkpoint-freq", "1024", "--out", str(tmp_path)]) == 0
    info = json.loads((tmp_path / "training.json").read_text())
    assert info["filter"] == "my_filters:StopWithin"
