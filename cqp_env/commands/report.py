"""`cqp-env report DIR`: learner × metric table (mean ± 95 % CI (t) over seeds) and the Figure 4.2/4.8/4.9 plots; with
oracle files (`cqp-env oracle`), headroom per segment, regret per learner and the cumulative-regret plot."""
from __future__ import annotations

from cqp_env.runs.report import write_report

HELP = ("summarise finished runs: table (mean ± 95 % CI (t) over seeds, post-switch recovery) and plots; headroom and "
        "regret where oracle files exist")


def configure(parser):
    parser.add_argument("results", help="results folder of `run` or `sweep`")
    parser.add_argument("--metrics", nargs="+", help="metrics to tabulate (default: accuracy and macro scores)")


def run(args) -> int:
    print(write_report(args.results, metrics=args.metrics))
    print(f"report.md and plots written under {args.results}/<scenario>/")
    return 0
