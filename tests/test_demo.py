"""`cqp-env demo` end to end on the problem-level version of the 0093 -> 0071 switch (seconds, no perception)."""
from cqp_env import cli


def test_demo_runs_the_switch_and_prints_the_report(tmp_path, capsys):
    assert cli.main(["demo", "--problems", "--frames", "6", "--workers", "1", "--out", str(tmp_path)]) == 0
    table = capsys.readouterr().out
    for learner in ("frozen", "adagrad", "adagrad-reset", "partial"):
        assert f"| {learner} | 1 |" in table
    assert "switches at frames [6]" in table
    for stage in ("1/4 prepare", "2/4 learners", "3/4 oracle", "4/4 summary"):
        assert f"== {stage}" in table
    lines = table.strip().splitlines()
    closing = next(line for line in lines if line.startswith("In this demo, "))  # winner, margin, headroom
    assert " recovered best (" in closing and "headroom" in closing
    ranked = [line.split("|")[1].strip() for line in lines if line.startswith("| ") and "| 1 |" in line][:4]
    assert closing.startswith(f"In this demo, {ranked[0]} recovered best")  # one ranking: the table's first row
    assert "macro_accuracy: " in table and "loss oracle: " in table  # every column glossed
    assert "regret.png" in table and "oracle__seed0.json" in table and lines[-1].startswith("next: ")
    assert "### Headroom" in table  # the oracle ran, so the report shows its headroom
    scenario_dir = tmp_path / "demo_problems_drive_0093_to_0071"
    assert (scenario_dir / "accuracy.png").stat().st_size > 0 and (scenario_dir / "report.md").is_file()
