"""`cqp-env tune-loss --scenario TRAINING_SCENARIO... --out loss.yaml`: the loss tuning of §4.4.1 (cqp_env.runs.tune_loss);
with `--learner NAME --loss LOSS`, the same budget for one learner's own rate under a fixed loss."""
from __future__ import annotations

import shlex
import sys
from pathlib import Path

from cqp_env.commands import add_backend_options, add_cache_option, add_import_option, add_kitti_option, add_repeatable_option
from cqp_env.runs.runner import frames_cache
from cqp_env.runs.tune_loss import LearnerSearch, tune
from cqp_env.scenarios import RANGE_SEGMENTS, range_world_seed

HELP = ("search the loss weights and adagrad-reset's lr, delta, v on training worlds (Optuna TPE, resumable), "
        "score the choice on held-out training worlds and write the loss file")


def configure(parser):
    add_search_options(parser, choose="10-17", score="20-27")
    parser.add_argument("--out", required=True,
                        help="loss file to write (with --learner: the learner's chosen spec); the search journal "
                             "is <out>.journal")
    parser.add_argument("--learner", metavar="NAME",
                        help="tune this learner's rate (lr; cocob alpha, vsgd lr_max; adagrad-reset lr, delta, v) "
                             "under --loss instead of the loss")
    parser.add_argument("--loss", metavar="LOSS", help="with --learner: thesis, thesis-per-step, tuned or a loss file")
    parser.add_argument("--trials", type=int, default=200, help="finished trials to reach (default 200)")
    parser.add_argument("--worlds", metavar="RANGE",
                        help="range of world seeds (training; default: the scenarios' own worlds:)")
    parser.add_argument("--timeout", type=float, metavar="SECONDS",
                        help="start no new trial after this many seconds (a rerun resumes the search)")
    parser.add_argument("--sampler-seed", type=int, default=0, help="seed of the TPE sampler (default 0)")
    add_import_option(parser)
    add_backend_options(parser, workers=False)


def search_cache(args) -> Path:
    """The searches' frames cache: --cache, else $CQP_ENV_CACHE, else .cache in the folder of --out."""
    out = Path(args.out)
    return frames_cache(out if out.suffix == "" else out.parent, args.cache)


def training_scenarios(args) -> list:
    """The searches' training scenarios, which `--scenario` / `--scenarios` must name."""
    if not args.scenarios:
        raise ValueError("name the training scenarios with --scenario FILE (repeatable) or --scenarios FILE ...")
    return args.scenarios


def add_search_options(parser, choose: str, score: str):
    """The options every search on training worlds takes: scenarios, workers, choosing and held-out run seeds,
    the frame cache and the KITTI root."""
    add_repeatable_option(parser, "scenario", "scenarios", "training scenario YAMLs, e.g. "
                          "scenarios/training/drives_switch.yaml; required", metavar="TRAINING_SCENARIO")
    parser.add_argument("--workers", type=int, default=2, help="trials evaluated at once (default 2)")
    first, last = (int(k) for k in choose.split("-"))
    parser.add_argument("--choose", default=choose, metavar="K-K",
                        help=f"run seeds the search chooses on (default {choose}: training worlds "
                             f"{range_world_seed('training', first)}-{range_world_seed('training', last, RANGE_SEGMENTS - 1)})")
    first, last = (int(k) for k in score.split("-"))
    parser.add_argument("--score", default=score, metavar="K-K",
                        help=f"held-out run seeds the choice is scored on (default {score}: worlds "
                             f"{range_world_seed('training', first)}-{range_world_seed('training', last, RANGE_SEGMENTS - 1)})")
    add_cache_option(parser, "the folder of --out")
    add_kitti_option(parser)


def run(args) -> int:
    if (args.learner is None) != (args.loss is None):
        raise ValueError("--learner and --loss go together (a learner's own rate under a fixed loss)")
    search = LearnerSearch(args.learner, args.loss) if args.learner else None
    command = "cqp-env tune-loss " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if sys.argv[1:2] == ["tune-loss"] else ""
    record = tune(training_scenarios(args), args.out, args.trials, args.workers, seed_range(args.choose, "--choose"),
                  seed_range(args.score, "--score"), worlds=args.worlds, cache_dir=search_cache(args), command=command,
                  sampler_seed=args.sampler_seed, timeout=args.timeout, search=search,
                  backend=args.backend, address=args.address, imports=args.imports)
    start = "defaults" if search else "thesis"
    held = record["held_out_score"]
    print(f"best of {record['trials']['complete']} trials: {record['best_value']:.4f} (trial {record['best_trial']}; "
          f"the {start} {record[f'{start}_value']:.4f}) on run seeds {args.choose}")
    print(f"held out (run seeds {args.score}): tuned {held['tuned']:.4f}, {start} {held[start]:.4f}, "
          f"frozen {held['frozen']:.4f}; learner {record['learner']}")
    print(f"written {args.out}")
    return 0


def seed_range(text: str, option: str) -> range:
    """'10-17' -> run seeds 10..17 (a single number is one seed)."""
    first, _, last = text.partition("-")
    try:
        seeds = range(int(first), int(last or first) + 1)
    except ValueError:
        raise ValueError(f"{option} must be K-K (a range of run seeds), got {text!r}") from None
    if not seeds:
        raise ValueError(f"{option} {text!r} is an empty range")
    return seeds
