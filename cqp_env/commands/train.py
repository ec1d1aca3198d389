"""`cqp-env train`: fit the pLDA unary classifier on labelled frames and write plda.npz with its provenance."""
from __future__ import annotations

import json
import shlex
import sys
from datetime import datetime, timezone
from pathlib import Path

from cqp_env.commands import add_kitti_option
from cqp_env.perception.pipeline import model_sets
from cqp_env.sources import SourceSpecError, open_source
from cqp_env.storage import write_text_atomic

HELP = "train the pLDA superpixel classifier (Table 3.1 features) on labelled frames"


def configure(parser):
    parser.add_argument("--source", action="append", required=True, metavar="SPEC",
                        help="labelled frame source (repeatable), e.g. 'synthetic:training?frames=60&seed=0' or "
                             "'kitti:../shared/data/kitti_unizg/train'")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="folder for plda.npz, its provenance plda.json and the per-frame sample cache")
    parser.add_argument("--every", type=int, default=1, metavar="K", help="use every K-th frame of each source (default 1)")
    parser.add_argument("--segments", type=int, default=1600, help="SLIC superpixels per image (default 1600)")
    parser.add_argument("--min-share", type=float, default=0.5,
                        help="keep superpixels whose majority class covers at least this share (default 0.5)")
    parser.add_argument("--solver", default="lsqr", choices=("lsqr", "eigen", "svd"), help="LDA solver (default lsqr)")
    add_kitti_option(parser)
    parser.add_argument("--install", nargs="?", const="simulated", choices=tuple(model_sets()), metavar="SET",
                        help="also replace the pLDA of a shipped model set (simulated, the default, or real) "
                             "and its provenance")


def provenance(sources, frames, command: str, n_samples: int, accuracy: float) -> dict:
    """What a fitted model was made from: the sources (identity, provenance), the frames and the command."""
    return {"command": command, "fitted": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "sources": [{"identity": source.identity, "provenance": getattr(source, "provenance", "simulated")}
                        for source in sources],
            "frames": [source.names[i] if hasattr(source, "names") else f"{source.identity}#{i}"
                       for source, i in frames.items],
            "superpixels": n_samples, "training_accuracy": round(accuracy, 4)}


def run(args) -> int:
    from cqp_env.perception.plda import PLDA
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
    command = " ".join(["cqp-env train", *(f"--source {shlex.quote(spec)}" for spec in args.source),
                        f"--every {args.every} --segments {args.segments} --min-share {args.min_share} "
                        f"--solver {args.solver}"])
    record = json.dumps(provenance(sources, frames, command, n, accuracy), indent=1)
    write_text_atomic(path.with_suffix(".json"), record + "\n")
    print(f"pLDA: {n} superpixels from {len(frames)} frames, training accuracy {accuracy:.3f} -> {path}")
    if args.install:
        target = model_sets()[args.install]["pLDA"]
        PLDA.load(path).save(target)
        write_text_atomic(target.with_suffix(".json"), record + "\n")
        print(f"installed as the {args.install} model set's pLDA: {target}")
    return 0
