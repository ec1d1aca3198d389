"""`cqp-env reproduce`: the thesis's Table 4.2 experiment on the drive scenarios' stand-ins —
fixed-Θ CQP (`frozen`) against online CQP (`adagrad-reset`) per drive — and its report."""
from __future__ import annotations

from pathlib import Path

from cqp_env.commands import add_kitti_option, parse_overrides

HELP = "run Table 4.2 (frozen vs adagrad-reset on each drive scenario) and write the report"
SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
DRIVES = ("drive_0071", "drive_0095", "drive_0038", "drive_0093")
LEARNERS = ("frozen", "adagrad-reset")


def configure(parser):
    parser.add_argument("--out", default="results/reproduce", help="results folder (default results/reproduce)")
    parser.add_argument("--scenarios", nargs="+", help=f"scenario files (default: {', '.join(DRIVES)} in scenarios/)")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--backend", choices=("local", "ray"), default="local")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override an env option")
    add_kitti_option(parser)


def run(args) -> int:
    from cqp_env.report import comparison_table, write_report  # noqa: PLC0415
    from cqp_env.runner import prepare_scenarios, sweep, sweep_tasks  # noqa: PLC0415

    scenarios = args.scenarios or [str(SCENARIO_DIR / f"{d}.yaml") for d in DRIVES]
    tasks = sweep_tasks(scenarios, list(LEARNERS), args.seeds, args.out, parse_overrides(args.set))
    prepare_scenarios(scenarios, args.out)
    sweep(tasks, backend=args.backend, workers=args.workers)
    print(write_report(args.out))
    print("## Table 4.2 (CQP = frozen Θ, online CQP = adagrad-reset)\n")
    print(comparison_table(args.out, *LEARNERS))
    return 0
