"""`cqp-env tune-learners --scenario TRAINING_SCENARIO... --loss LOSS... --out DIR`: every learner's own rate
with the same budget under each loss (cqp_env.runs.tune_learners), gathered in DIR/learners.yaml."""
from __future__ import annotations

import shlex
import sys

from cqp_env.commands import add_backend_options, add_import_option, add_learners_option
from cqp_env.commands.tune_loss import add_search_options, search_cache, seed_range, training_scenarios
from cqp_env.runs.tune_learners import tune_learners

HELP = ("tune every learner's own rate with the same budget under each loss on training worlds (one resumable "
        "search each) and gather the chosen specs in DIR/learners.yaml")


def configure(parser):
    add_search_options(parser, choose="10-13", score="20-23")
    parser.add_argument("--loss", action="append", required=True, metavar="LOSS",
                        help="loss to tune under (repeatable): thesis, thesis-per-step, tuned or a loss file")
    add_learners_option(parser, "learners to tune; default: every learner with a rate")
    add_import_option(parser)
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="folder of the searches (DIR/<loss>/<learner>.yaml and journals) and DIR/learners.yaml")
    parser.add_argument("--trials", type=int, default=12, help="finished trials per search (default 12)")
    add_backend_options(parser, workers=False)


def run(args) -> int:
    command = ("cqp-env tune-learners " + " ".join(shlex.quote(a) for a in sys.argv[2:])
               if sys.argv[1:2] == ["tune-learners"] else "")
    data = tune_learners(training_scenarios(args), args.out, args.loss, args.learners, args.trials, args.workers,
                         seed_range(args.choose, "--choose"), seed_range(args.score, "--score"),
                         cache_dir=search_cache(args), command=command, backend=args.backend, address=args.address,
                         imports=args.imports)
    for loss, entry in data["losses"].items():
        for name, row in entry["learners"].items():
            held = row["held_out"]
            print(f"{loss:>16} {row['spec']:<60} held out: tuned {held['tuned']:.4f}, defaults "
                  f"{held['defaults']:.4f}, frozen {held['frozen']:.4f}")
    print(f"written {args.out}/learners.yaml")
    return 0
