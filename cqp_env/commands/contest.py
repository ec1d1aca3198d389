"""`cqp-env contest SCENARIO --learners A B … [--baseline frozen]`: every learner against the baseline, paired on
the scenario's evaluation worlds, with a verdict each (cqp_env.runs.contest)."""
from __future__ import annotations

import os

from cqp_env.commands import (add_backend_options, add_import_option, add_kitti_option, add_learners_option,
                              add_worlds_option, check_runs, parse_overrides)
from cqp_env.runs.contest import BLOCK, Contest, run_contest

HELP = "is my learner better than the baseline? paired verdicts over worlds (resumable)"


def configure(parser):
    parser.add_argument("scenario", help="scenario YAML file or shipped scenario name")
    add_learners_option(parser, "learners to compare with the baseline: a bare name runs its tuned spec under the "
                                "contest's loss (cqp_env/runs/learners.yaml), a spec with parameters runs as given")
    parser.add_argument("--baseline", default="frozen", metavar="NAME[:k=v,...]", help="what every learner is compared "
                        "with (default frozen)")
    add_import_option(parser)
    parser.add_argument("--out", required=True, help="results folder (runs, contest.json, contest.md, contest.png)")
    parser.add_argument("--n-worlds", type=int, default=10, metavar="N",
                        help="worlds to compare on: run seeds 0..N-1 (default 10; at most 100)")
    parser.add_argument("--until-decided", action="store_true",
                        help=f"add {BLOCK} worlds at a time until every verdict is decided or --max-worlds is reached "
                             "(verdicts then use a boundary valid under that stopping)")
    parser.add_argument("--max-worlds", type=int, metavar="M", help="with --until-decided: the most worlds to use")
    parser.add_argument("--delta", type=float, default=0.01,
                        help="equivalence margin in the metric's units (default 0.01 = 1 point of accuracy)")
    parser.add_argument("--metric", help="what is compared (default: recovery where the scenario switches, else "
                                         "accuracy)")
    parser.add_argument("--frames", type=int, metavar="N", help="cut every segment to its first N frames")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override an env option, e.g. --set loss=tuned")
    add_backend_options(parser)
    parser.add_argument("--cache", metavar="DIR", help="folder for prepared frames (default: $CQP_ENV_CACHE, else "
                                                       "OUT/.cache)")
    add_worlds_option(parser, default="evaluation (a contest needs a range)")
    add_kitti_option(parser)


def run(args) -> int:
    if not args.learners:
        raise ValueError("name the learners to compare: --learners A B …")
    overrides = parse_overrides(args.set)
    check_runs([args.scenario], [*args.learners, args.baseline], overrides, seeds=[], worlds=args.worlds)
    contest = Contest.build(args.scenario, args.learners, args.out, baseline=args.baseline,
                            worlds=args.worlds or "evaluation", metric=args.metric, delta=args.delta,
                            frames=args.frames, overrides=overrides, imports=args.imports)
    if args.cache:  # the runner's workers find the frames cache through the one default (runner.frames_cache)
        os.environ["CQP_ENV_CACHE"] = os.path.abspath(os.path.expanduser(args.cache))
    result = run_contest(contest, n_worlds=args.n_worlds, until_decided=args.until_decided,
                         max_worlds=args.max_worlds, backend=args.backend, workers=args.workers, address=args.address)
    print(result.table())
    print(f"\nwritten {contest.out}/contest.json, contest.md and contest.png")
    return 0
