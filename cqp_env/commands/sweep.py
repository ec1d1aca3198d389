"""`cqp-env sweep SCENARIO...`: scenarios × learners × seeds on a process pool or Ray; finished runs are kept."""
from __future__ import annotations

from dataclasses import replace

from cqp_env.commands import (add_backend_options, add_import_option, add_kitti_option, add_learners_option, add_seeds_option, add_worlds_option, check_runs,
                              parse_overrides, scenario_for_run)
from cqp_env.runs.runner import sweep, sweep_tasks

HELP = "sweep scenarios x learners x seeds on a local process pool or Ray (resumable)"


def configure(parser):
    parser.add_argument("scenarios", nargs="+", help="scenario YAML files")
    add_learners_option(parser, "learner specs; default: each scenario's learners")
    add_import_option(parser)
    add_seeds_option(parser, "run seeds; default: each scenario's seeds")
    parser.add_argument("--out", required=True, help="results folder")
    add_backend_options(parser)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override an env option")
    add_worlds_option(parser)
    add_kitti_option(parser)


def run(args) -> int:
    scenarios = check_runs(args.scenarios, args.learners, parse_overrides(args.set), args.seeds, args.worlds)
    tasks = [replace(task, scenario=scenario_for_run(task.scenario, task.seed, args.worlds, args.out))
             for task in sweep_tasks(scenarios, args.learners, args.seeds, args.out, parse_overrides(args.set),
                                     args.imports)]
    sweep(tasks, backend=args.backend, workers=args.workers, address=args.address)
    print(f"{len(tasks)} runs finished in {args.out}; `cqp-env report {args.out}` summarises them")
    return 0
