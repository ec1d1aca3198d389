"""`cqp-env run SCENARIO`: each learner over the scenario (per-frame CSV + JSON summary per learner and seed)."""
from __future__ import annotations

from cqp_env.commands import (add_cache_option, add_kitti_option, add_import_option, add_learners_option, add_seeds_option, add_worlds_option, check_runs,
                              parse_overrides, scenario_for_run)
from cqp_env.runs.runner import RunTask, run_one

HELP = "run learners over a scenario; results (CSV per frame, JSON summary) are resumable per learner"


def configure(parser):
    parser.add_argument("scenario", help="scenario YAML file")
    add_learners_option(parser)
    add_import_option(parser)
    add_seeds_option(parser)
    parser.add_argument("--out", required=True, help="results folder")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override an env option, e.g. --set B=10 --set gradient=fd")
    add_cache_option(parser)
    add_worlds_option(parser)
    add_kitti_option(parser)


def run(args) -> int:
    overrides = parse_overrides(args.set)
    (scenario,) = check_runs([args.scenario], args.learners, overrides, args.seeds, args.worlds)
    seeds = args.seeds if args.seeds is not None else scenario.seeds
    runs = {seed: scenario_for_run(scenario, seed, args.worlds, args.out) for seed in seeds}
    for learner in args.learners or scenario.learners:
        for seed in seeds:
            summary = run_one(runs[seed], learner, seed, args.out, overrides, cache_dir=args.cache)
            print(f"{summary['scenario']}  {learner:<24} seed {seed}: accuracy {summary['accuracy']:.4f}  "
                  f"macro F1 {summary['macro_f1']:.4f}  recovery {summary['recovery']:.4f}")
    folder = RunTask(runs[seeds[0]], "x", 0, args.out).stem.parent
    print(f"results: {folder}/ (a CSV per frame and a JSON summary per learner and seed); "
          f"`cqp-env report {args.out}` writes the tables and plots")
    return 0
