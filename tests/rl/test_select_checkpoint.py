"""The checkpoint selection script's bookkeeping (benchmarks/select_checkpoint.py): which models
it finds and how it scores a check's rows."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "select_checkpoint.py"


def _module():
    spec = importlib.util.spec_from_file_location("select_checkpoint", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_candidates_are_every_checkpoint_and_the_final_model_with_the_run_record(tmp_path):
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    for steps in (150, 100):
        (run / "checkpoints" / f"model_{steps}_steps.zip").write_text(f"ckpt {steps}")
    (run / "checkpoints" / "model_replay_buffer.zip").write_text("not a checkpoint")
    (run / "model.zip").write_text("final")
    (run / "training.json").write_text(json.dumps({"timesteps": 200}))
    found = _module().candidates(run, tmp_path / "out")
    assert [s for s, _ in found] == [100, 150, 200]
    assert [p.read_text() for _, p in found] == ["ckpt 100", "ckpt 150", "final"]
    assert all((p.parent / "training.json").is_file() for _, p in found)
    # the last checkpoint at the final step count is the final model, not a second candidate
    (run / "checkpoints" / "model_200_steps.zip").write_text("ckpt 200")
    found = _module().candidates(run, tmp_path / "out2")
    assert [s for s, _ in found] == [100, 150, 200] and found[-1][1].read_text() == "final"


def test_summary_passes_only_complete_episodes_without_a_long_stall():
    rows = [{"seed": 1, "placements_done": 30, "longest_stall_s": 12.0, "completion_time_s": 60.0,
             "contacts_robot_caused": 0},
            {"seed": 2, "placements_done": 30, "longest_stall_s": 30.5, "completion_time_s": 90.0,
             "contacts_robot_caused": 0},
            {"seed": 3, "placements_done": 19, "longest_stall_s": 288.7,
             "completion_time_s": 400.0, "contacts_robot_caused": 2}]
    out = _module().summary(rows, 30)
    assert out["passed"] == 1 and out["episodes"] == 3
    assert out["longest_stall_s"] == 288.7 and out["robot_caused_contacts"] == 2
    assert out["failing"] == [[2, 30, 30.5], [3, 19, 288.7]]
    assert out["mean_time_s"] == 183.33
