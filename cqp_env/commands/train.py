"""`cqp-env train`: fit the pLDA unary classifier on labelled frames and write plda.npz."""
from __future__ import annotations

import sys
from pathlib import Path

from cqp_env.commands import add_kitti_option
from cqp_env.perception.plda import PRETRAINED_PATH
from cqp_env.sources import SourceSpecError, open_source

HELP = "train the pLDA superpixel classifier (Table 3.1 features) on labelled frames"


def configure(parser):
    parser.add_argument("--source", action="append", required=True, metavar="SPEC",
                        help="labelled frame source (repeatable), e.g. 'synthetic:training?frames=60&seed=0'")
    parser.add_argument("--out", required=True, metavar="DIR", help="folder for plda.npz and the per-frame sample cache")
    parser.add_argument("--every", type=int, default=1, metavar="K", help="use every K-th frame of each source (default 1)")
    parser.add_argument("--segments", type=int, default=1600, help="SLIC superpixels per image (default 1600)")
    parser.add_argument("--min-share", type=float, default=0.5,
                        help="keep superpixels whose majority class covers at least this share (default 0.5)")
    parser.add_argument("--solver", default="lsqr", choices=("lsqr", "eigen", "svd"), help="LDA solver (default lsqr)")
    add_kitti_option(parser)
    parser.add_argument("--install", action="store_true", help="also replace the model shipped with the package")


def run(args) -> int:
    from cqp_env.perception.training import FrameSelection, train_plda

    if args.every < 1:
        print(f"cqp-env train: --every must be ≥ 1, got {args.every}", file=sys.stderr)
        return 2
    if not 0.0 < args.min_share <= 1.0:
        print(f"cqp-env train: --min-share must lie in (0, 1], got {args.min_share}", file=sys.stderr)
        return 2
    try:
        sources = [open_source(spec) for spec in args.source]
    except SourceSpecError as error:
        print(f"cqp-env train: {error}", file=sys.stderr)
        return 2
    out = Path(args.out)
    frames = FrameSelection(sources, every=args.every)
    shrinkage = None if args.solver == "svd" else "auto"
    model, accuracy, n = train_plda(frames, cache_dir=out / "cache", n_segments=args.segments,
                                    min_share=args.min_share, solver=args.solver, shrinkage=shrinkage)
    path = model.save(out / "plda.npz")
    print(f"pLDA: {n} superpixels from {len(frames)} frames, training accuracy {accuracy:.3f} -> {path}")
    if args.install:
        model.save(PRETRAINED_PATH)
        print(f"installed as {PRETRAINED_PATH}")
    return 0
