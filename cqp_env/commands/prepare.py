"""`cqp-env prepare`: turn a frame source into cached FrameProblem files (superpixels, unaries, laser constraints, references)."""
from __future__ import annotations

from collections import Counter

from cqp_env.commands import add_kitti_option, parse_overrides
from cqp_env.perception.cache import opened_source, prepare_source, source_model_set
from cqp_env.perception.pipeline import PerceptionSettings, model_sets
from cqp_env.problem import FrameProblem

GROUND_TRUTH = {"pixels": "label images, scored on pixels", "laser_points": "labelled laser points, scored on superpixels",
                "none": "none"}
HELP = "prepare a KITTI folder or synthetic:<profile> into cached FrameProblem .npz files"


def configure(parser):
    parser.add_argument("source", metavar="SOURCE",
                        help="KITTI raw drive, object folder, odometry sequence "
                             "('kitti:ROOT/sequences/SS[?pixel_labels=PATH]') or labelled-image folder (image/, label/); "
                             "'kitti:<date>_drive_<id>' (under the KITTI root) or "
                             "'synthetic:<profile name or YAML path>[?frames=N&seed=S&resolution=D&shift=NAME:SEVERITY]'")
    parser.add_argument("--out", required=True, metavar="DIR", help="cache folder; frames go to DIR/<key>/")
    parser.add_argument("--frames", type=int, default=None, metavar="N", help="prepare only the first N frames")
    parser.add_argument("--workers", type=int, default=2, metavar="W", help="parallel processes (default 2)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a perception setting, e.g. --set cluster_radius=0.5 (repeatable)")
    parser.add_argument("--models", choices=tuple(model_sets()),
                        help="shipped classifiers: fitted on the simulated world or on real KITTI frames "
                             "(default: by the frames' provenance)")
    parser.add_argument("--plda", metavar="PATH", help="pLDA model file (default: the model set's)")
    parser.add_argument("--fcn", metavar="PATH", help="FCN weights file (default: the model set's)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_kitti_option(parser)


def run(args) -> int:
    settings = PerceptionSettings.from_mapping(parse_overrides(args.set), where="--set")
    source = opened_source(args.source)
    model_set = args.models or source_model_set(source)
    paths = prepare_source(args.source, args.out, frames=args.frames, settings=settings, plda_path=args.plda,
                           fcn_path=args.fcn, workers=args.workers, progress=not args.quiet, model_set=model_set)
    problems = [FrameProblem.load(path) for path in paths]
    truth = Counter(p.meta.get("ground_truth", "none") for p in problems)
    models = problems[0].meta["models"]
    print(f"{len(paths)} frames prepared in {paths[0].parent}")
    print(f"  frames: {getattr(source, 'provenance', 'simulated')}, "
          f"{'with laser scans' if getattr(source, 'has_scans', True) else 'no laser scans (no laser references)'}; "
          f"classifiers: {model_set} (pLDA {models['pLDA']}, FCN {models['FCN'] or 'none'})")
    print("  ground truth: " + ", ".join(f"{GROUND_TRUTH[name]} ({count} frames)" for name, count in sorted(truth.items())))
    print(f"  mean per frame: {sum(p.m for p in problems) / len(problems):.0f} superpixels, "
          f"{sum(p.n_groups for p in problems) / len(problems):.1f} laser segments, "
          f"{sum(int((p.agree >= 0).sum()) for p in problems) / len(problems):.0f} reference labels")
    return 0
