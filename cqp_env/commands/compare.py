"""`cqp-env compare`: the solver comparison of §3.4 at the thesis's size (m = 1600), in under two minutes."""
from __future__ import annotations

from cqp_env.crf.compare import THESIS_SIZE, run_and_report

HELP = "compare CQP with QP, LBP, ICM, MCMC, HOP and SLSQP at m = 1600 (time and objective table)"


def configure(parser):
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per method (median)")
    parser.add_argument("--pairwise", choices=("contrast", "constant"), default="contrast",
                        help="pairwise form: Eq. 3.5 (default) or Eq. 4.2")
    parser.add_argument("--seed", type=int, default=0, help="random_problem seed")
    parser.add_argument("--out", default=None, help="folder for solver_comparison.json and solver_times.png")


def run(args) -> int:
    # m = 100 is measured too, so that SLSQP's cubic cost can be extrapolated instead of run at m = 1600
    run_and_report(sizes=(100, THESIS_SIZE), repeats=args.repeats, pairwise=args.pairwise, seed=args.seed,
                   general_budget=20.0, out=args.out)
    return 0
