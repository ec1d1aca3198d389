"""Chapter 4's Table 4.2 experiment on the drive scenarios' stand-ins: fixed-Θ CQP (`frozen`) against online CQP
(`adagrad-reset`) per drive, run with the runner and written to DIR/chapter4/ with the report."""
from __future__ import annotations

from pathlib import Path

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
DRIVES = ("drive_0071", "drive_0095", "drive_0038", "drive_0093")
LEARNERS = ("frozen", "adagrad-reset")


def reproduce(out, scenarios=None, seeds=(0,), overrides=None, backend: str = "local", workers: int = 2) -> str:
    """Run Table 4.2 into `out` and return the report's Markdown with the table."""
    from cqp_env.report import comparison_table, write_report  # noqa: PLC0415
    from cqp_env.runner import prepare_scenarios, sweep, sweep_tasks  # noqa: PLC0415

    out = str(out)
    scenarios = scenarios or [str(SCENARIO_DIR / f"{d}.yaml") for d in DRIVES]
    tasks = sweep_tasks(scenarios, list(LEARNERS), list(seeds), out, overrides or {})
    prepare_scenarios(scenarios, out)
    sweep(tasks, backend=backend, workers=workers)
    report = write_report(out)
    return f"{report}\n## Table 4.2 (CQP = frozen Θ, online CQP = adagrad-reset)\n\n{comparison_table(out, *LEARNERS)}"
