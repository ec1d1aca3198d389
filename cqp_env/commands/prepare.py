"""`cqp-env prepare`: turn a frame source into cached FrameProblem files (superpixels, unaries, laser constraints, references)."""
from __future__ import annotations

from cqp_env.commands import add_kitti_option, parse_overrides
from cqp_env.perception.cache import prepare_source
from cqp_env.perception.pipeline import PerceptionSettings

HELP = "prepare a KITTI drive/object folder or synthetic:<profile> into cached FrameProblem .npz files"


def configure(parser):
    parser.add_argument("source", metavar="SOURCE",
                        help="KITTI raw drive or object folder, 'kitti:<date>_drive_<id>' (under the KITTI root) "
                             "or 'synthetic:<profile name or YAML path>[?frames=N&seed=S&resolution=D"
                             "&shift=NAME:SEVERITY]'")
    parser.add_argument("--out", required=True, metavar="DIR", help="cache folder; frames go to DIR/<key>/")
    parser.add_argument("--frames", type=int, default=None, metavar="N", help="prepare only the first N frames")
    parser.add_argument("--workers", type=int, default=2, metavar="W", help="parallel processes (default 2)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a perception setting, e.g. --set cluster_radius=0.5 (repeatable)")
    parser.add_argument("--plda", metavar="PATH", help="pLDA model file (default: the shipped one)")
    parser.add_argument("--fcn", metavar="PATH", help="FCN weights file (default: the shipped one)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_kitti_option(parser)


def run(args) -> int:
    settings = PerceptionSettings.from_mapping(parse_overrides(args.set), where="--set")
    paths = prepare_source(args.source, args.out, frames=args.frames, settings=settings, plda_path=args.plda,
                           fcn_path=args.fcn, workers=args.workers, progress=not args.quiet)
    print(f"{len(paths)} frames prepared in {paths[0].parent}")
    return 0
