"""`cqp-env demo` end to end on the problem-level version of the 0093 -> 0071 switch (seconds, no perception)."""
from cqp_env import cli


def test_demo_runs_the_switch_and_prints_the_report(tmp_path, capsys):
    assert cli.main(["demo", "--problems", "--frames", "6", "--workers", "1", "--out", str(tmp_path)]) == 0
    table = capsys.readouterr().out
    for learner in ("frozen", "adagrad", "adagrad-reset", "partial"):
        assert f"| {learner} | 1 |" in table
    assert "switches at frames [6]" in table
    last = table.strip().splitlines()[-1]  # the closing sentence: the winner, its margin, the oracle's headroom
    assert last.startswith("In this demo, ") and " recovered best (" in last and "headroom" in last
    assert "### Headroom" in table  # the oracle ran, so the report shows its headroom
    scenario_dir = tmp_path / "demo_problems_drive_0093_to_0071"
    assert (scenario_dir / "accuracy.png").stat().st_size > 0 and (scenario_dir / "report.md").is_file()
