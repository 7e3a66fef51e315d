"""The report's tables from result rows (as read back from results.csv: strings)."""

from __future__ import annotations

from hri_safety_gym.evaluation.report import completion_overview, summary_rows, write_report
from hri_safety_gym.evaluation.runner import ROW_FIELDS


def _row(env: str, method: str, episode: int, time: float, truncated: bool,
         fast_forward: float = 0.0, status: str = "ok") -> dict[str, str]:
    row = {k: "" for k in ROW_FIELDS}
    row.update(env=env, method=method, episode=str(episode), completion_time_s=str(time),
               truncated=str(truncated), fast_forward_s=str(fast_forward), status=status,
               placements_done="3", contacts="0", contacts_robot_caused="0",
               contacts_human_caused="0", iso_limit_exceeded="False", peak_contact_force_n="0",
               peak_robot_caused_force_n="0", min_distance_m="0.2",
               mean_scale="0.5")
    return row


ROWS = [_row("Setup2-v1", "M-4", 0, 40.0, False), _row("Setup2-v1", "M-4", 1, 44.0, False),
        _row("Setup2-v1", "M-1", 0, 400.0, True, fast_forward=380.0),
        _row("Setup10-v1", "none", 0, 30.0, False),
        _row("Setup2-v1", "none", 0, 30.0, False),
        _row("Setup2-v1", "none", 1, 0.0, False, status="failed"),
        _row("TC1-v1", "M-4", 0, 8.0, True)]


def test_the_completion_overview_is_setups_by_methods_in_the_registry_order():
    table, columns = completion_overview(ROWS)
    assert columns == ["env", "none", "M-1", "M-4"]
    assert [line["env"] for line in table] == ["Setup2-v1", "Setup10-v1"]
    setup2 = table[0]
    assert setup2["M-4"] == "42.0 ± 2.8"
    assert setup2["M-1"] == "400.0 (1/1 cut)"
    assert setup2["none"] == "30.0"          # the failed episode does not count
    assert table[1]["M-1"] == "-"


def test_the_report_lists_the_fast_forwarded_episodes(tmp_path):
    text = write_report(tmp_path, ROWS, {"seed": 0}).read_text()
    assert "## Task completion time (s)" in text
    assert "## Stalled episodes" in text
    assert "| Setup2-v1 | M-1 | 1/1 | 20.0 | 3.0 |" in text
    assert "## Failed episodes" in text


def test_the_env_table_splits_contacts_by_cause_and_judges_the_robots_only():
    human = _row("Setup1-v1", "none", 0, 20.0, True)
    human.update(contacts="7", contacts_human_caused="7", peak_contact_force_n="5000")
    robot = _row("Setup1-v1", "none", 1, 20.0, True)
    robot.update(contacts="4", contacts_robot_caused="3", contacts_human_caused="1",
                 peak_contact_force_n="90", peak_robot_caused_force_n="80",
                 iso_limit_exceeded="True")
    old = {k: v for k, v in _row("Setup1-v1", "M-4", 0, 20.0, True).items()
           if k not in ("contacts_robot_caused", "contacts_human_caused")}
    old.update(contacts="2", contacts_robot_moving="1")   # a results.csv of an older version
    (none, m4), = [summary_rows([human, robot, old])["Setup1-v1"]]
    assert none["robot-caused contacts"] == "3" and none["human-caused contacts"] == "8"
    assert none["peak solver force (N)"] == "5000"
    assert none["peak robot-caused solver force (N)"] == "80"
    assert none["ISO/TS 15066 exceeded (robot-caused)"] == "1"
    assert m4["robot-caused contacts"] == "1" and m4["human-caused contacts"] == "1"
