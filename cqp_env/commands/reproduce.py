"""`cqp-env reproduce [--chapter 3|4] [--quick] --out DIR`: the thesis's experiments, each chapter under DIR/chapterN/
(cqp_env.reproduce.chapter3, .chapter4), and DIR/index.html over whatever both have written."""
from __future__ import annotations

import dataclasses
from pathlib import Path

from cqp_env.commands import add_cache_option, add_kitti_option, add_seeds_option
from cqp_env.crf.loss_file import resolve_loss
from cqp_env.online.scenario_frames import results_cache_dir
from cqp_env.reproduce import chapter3, chapter4, index
from cqp_env.reproduce.chapter3 import real as chapter3_real
from cqp_env.sources import open_source
from cqp_env.runs.runner import frames_cache

HELP = ("regenerate the thesis's tables and figures: Chapter 3 (Tables 3.2/3.3, Figures 3.9/3.10/3.12 on "
        "held-out drive stand-ins) and Chapter 4 (Tables 4.2/4.3, Figures 4.2/4.6/4.8/4.9/4.10 on evaluation worlds, "
        "under each loss) with the leaderboard of every learner")


def configure(parser):
    parser.add_argument("--chapter", choices=("3", "4"), action="append",
                        help="chapter to regenerate (repeatable; default: both)")
    parser.add_argument("--out", default="results/reproduce", help="results folder (default results/reproduce)")
    parser.add_argument("--quick", action="store_true",
                        help="a small configuration (Chapter 3: two worlds per drive, one frame each, two weights; Chapter 4: two worlds, "
                             "4 frames per segment, B ∈ {1, 10}, three leaderboard scenarios)")
    add_seeds_option(parser, "run seeds, one world each (default: 0 1 2 3 4, quick 0 1)")
    add_cache_option(parser)  # Chapter 3's; Chapter 4 keeps OUT/.cache
    parser.add_argument("--real", action="append", metavar="SOURCE",
                        help="Chapter 3 on real labelled frames instead of the stand-ins (repeatable): a labelled-image "
                             "folder 'kitti:PATH' or a sequence 'kitti:ROOT/sequences/SS?pixel_labels=PATH'; writes "
                             "OUT/chapter3-real/ (cqp_env.reproduce.chapter3.real)")
    parser.add_argument("--train", metavar="SOURCE",
                        help="with --real: real labelled frames to fit pLDA and search the pairwise weight on (without "
                             "it the shipped real pLDA runs and only the unit-Θ table is made)")
    parser.add_argument("--losses", nargs="+", metavar="LOSS",
                        help="Chapter 4: losses to run each item under (default: thesis tuned; tuned is left out, "
                             "with a note, while its loss file does not exist)")
    parser.add_argument("--frames", type=int, metavar="N",
                        help="Chapter 4: frames per segment of every scenario, Figure 4.9's window at most N "
                             "(default: quick 4, full the scenarios' own)")
    parser.add_argument("--oracle-budget", choices=("quick", "full"),
                        help="Chapter 4: how hard the hindsight oracles search (default: quick with --quick, else "
                             "full; quick is 30 Adam steps from Θ = 1, so its headroom is a lower bound)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local", help="Chapter 4: sweep backend")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes (Chapter 3: worlds evaluated at once; Chapter 4: the sweep's)")
    parser.add_argument("--address", help="Chapter 4 with --backend ray: the Ray cluster's address (default: start a "
                                          "local Ray)")
    add_kitti_option(parser)


def run(args) -> int:
    out = Path(args.out)
    chapters = args.chapter or ["3", "4"]
    if args.real or args.train:
        return _real_chapter3(args, out, chapters)
    config4 = _chapter4_config(args, chapter4) if "4" in chapters else None  # checked before any work starts
    if "3" in chapters:
        config = chapter3.QUICK if args.quick else chapter3.FULL
        if args.seeds:
            config = config.with_run_seeds(args.seeds)
        print(chapter3.reproduce(out / "chapter3", config, cache_dir=frames_cache(out, args.cache),
                                 workers=args.workers))
    if config4 is not None:
        print(chapter4.reproduce(out / "chapter4", config4, backend=args.backend, workers=args.workers,
                                 address=args.address))
    print(f"index: {index.write_index(out)}")
    return 0


def _real_chapter3(args, out, chapters) -> int:
    """`--real`: Chapter 3 on real frames only (the sources are opened, so a bad one fails before any work)."""
    if chapters != ["3"] or not args.real:
        raise ValueError("--real and --train belong to Chapter 3: give --chapter 3 and at least one --real SOURCE")
    for spec in args.real + ([args.train] if args.train else []):
        open_source(spec)
    print(chapter3_real.reproduce(out, args.real, args.train, cache_dir=args.cache or out / ".cache"))
    print(f"index: {index.write_index(out)}")
    return 0


def _chapter4_config(args, chapter4):
    """Chapter 4's configuration from --quick, --seeds, --losses, --frames and --oracle-budget; a bad one is a
    ValueError."""
    config = chapter4.QUICK if args.quick else chapter4.FULL
    if args.seeds:
        config = config.with_run_seeds(args.seeds)
    if args.losses:
        for loss in args.losses:
            if loss != "tuned":  # `tuned` may not exist yet: chapter 4 then reports without it, with a note
                resolve_loss(loss)
        config = dataclasses.replace(config, losses=tuple(args.losses))
    if args.frames is not None:
        config = config.with_frames(args.frames)
    if args.oracle_budget is not None:
        budget = (chapter4.QUICK if args.oracle_budget == "quick" else chapter4.FULL).oracle_budget
        config = dataclasses.replace(config, oracle_budget=budget)
    return config
