"""`cqp-env train-fcn`: train the small foreground FCN on labelled frames, report held-out precision/recall."""
from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

from cqp_env.commands import add_kitti_option
from cqp_env.commands.train import provenance
from cqp_env.perception.pipeline import model_sets
from cqp_env.sources import SourceSpecError, open_source
from cqp_env.core.storage import write_text_atomic
# training and torch are imported inside `run`: torch takes seconds to load and `cqp-env --help` must not pay for it

HELP = "train the foreground FCN (pedestrians/cyclists, vehicles) on labelled frames and write fcn.npz"


def configure(parser):
    parser.add_argument("--source", action="append", required=True, metavar="SPEC",
                        help="labelled training source (repeatable), e.g. 'synthetic:training?frames=120&seed=0'")
    parser.add_argument("--heldout", action="append", default=[], metavar="SPEC",
                        help="labelled held-out source (repeatable) for per-class precision and recall")
    parser.add_argument("--out", required=True, metavar="DIR", help="folder for fcn.npz, the resumable checkpoint and the per-frame data cache")
    parser.add_argument("--every", type=int, default=1, metavar="K", help="use every K-th frame of each training and held-out source (default 1)")
    parser.add_argument("--epochs", type=int, default=30, help="passes over the training frames (default 30)")
    parser.add_argument("--batch-size", type=int, default=8, help="crops per step (default 8)")
    parser.add_argument("--lr", type=float, default=3e-3, help="peak Adam learning rate of the one-cycle schedule")
    parser.add_argument("--scale", type=float, default=0.5, help="input downscaling of the network (default 0.5)")
    parser.add_argument("--seed", type=int, default=0, help="weight initialisation and crop seed")
    parser.add_argument("--threads", type=int, default=1,
                        help="torch threads (default 1: on a shared machine one thread trains faster than two)")
    add_kitti_option(parser)
    parser.add_argument("--install", nargs="?", const="simulated", choices=tuple(model_sets()), metavar="SET",
                        help="also replace the FCN of a shipped model set (simulated, the default, or real) and its "
                             "provenance")


def run(args) -> int:
    from cqp_env.perception.training import FrameSelection, evaluate_fcn, fcn_training_data, train_fcn

    for name in ("every", "epochs", "batch_size", "threads"):
        if getattr(args, name) < 1:
            print(f"cqp-env train-fcn: --{name.replace('_', '-')} must be ≥ 1, got {getattr(args, name)}", file=sys.stderr)
            return 2
    if not 0.0 < args.scale <= 1.0 or not args.lr > 0:
        print(f"cqp-env train-fcn: need 0 < --scale ≤ 1 and --lr > 0, got {args.scale} and {args.lr}", file=sys.stderr)
        return 2
    try:
        sources = [open_source(spec) for spec in args.source]
        heldout = [open_source(spec) for spec in args.heldout]
    except SourceSpecError as error:
        print(f"cqp-env train-fcn: {error}", file=sys.stderr)
        return 2
    import torch

    torch.set_num_threads(args.threads)
    out = Path(args.out)
    frames = FrameSelection(sources, every=args.every)
    images, targets = fcn_training_data(frames, scale=args.scale, cache_dir=out / "cache")
    model = train_fcn(images, targets, epochs=args.epochs, batch_size=args.batch_size, lr=args.lr, scale=args.scale,
                      seed=args.seed, checkpoint=out / "fcn-checkpoint.npz")
    path = model.save(out / "fcn.npz")
    command = " ".join(["cqp-env train-fcn", *(f"--source {shlex.quote(spec)}" for spec in args.source),
                        f"--every {args.every} --epochs {args.epochs} --batch-size {args.batch_size} --lr {args.lr} "
                        f"--scale {args.scale} --seed {args.seed}"])
    record = json.dumps(provenance(sources, frames, command), indent=1) + "\n"
    write_text_atomic(path.with_suffix(".json"), record)
    print(f"FCN trained on {len(images)} frames -> {path}")
    if heldout:
        scores = evaluate_fcn(model, FrameSelection(heldout, every=args.every))
        names = {0: "pedestrian_cyclist", 5: "vehicle"}
        for class_id, score in scores.items():
            print(f"held-out {names[class_id]:>18}: precision {score['precision']:.3f}  recall {score['recall']:.3f}  "
                  f"({score['support']} pixels)")
        (out / "fcn-heldout.json").write_text(json.dumps({"heldout": args.heldout, "scores": scores}, indent=1))
    if args.install:
        target = model_sets()[args.install]["FCN"]
        if target is None:
            print(f"cqp-env train-fcn: the {args.install} model set runs without an FCN (model_sets.yaml); "
                  "name its file there first", file=sys.stderr)
            return 2
        model.save(target)
        write_text_atomic(target.with_suffix(".json"), record)
        print(f"installed as the {args.install} model set's FCN: {target}")
    return 0
