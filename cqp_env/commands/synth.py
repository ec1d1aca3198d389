"""`cqp-env synth`: simulate a drive and write it in the KITTI raw layout (resumes an interrupted run)."""
from __future__ import annotations

# the simulated world is imported inside `run`: it loads open3d, which takes seconds, and `cqp-env --help` must not pay for it

HELP = "simulate a drive of a scene profile and write it as a KITTI raw drive (with semantic/ ground truth)"


def configure(parser):
    parser.add_argument("--profile", required=True,
                        help="scene profile of the simulated world: a shipped profile's name or a profile YAML path")
    parser.add_argument("--frames", type=int, required=True, help="number of frames to write (10 per second)")
    parser.add_argument("--out", required=True, help="output root; the drive goes to OUT/<date>/<date>_drive_<id>_sync")
    parser.add_argument("--seed", type=int, default=0, help="world seed (default 0); same seed, same bytes")
    parser.add_argument("--start", type=int, default=0, help="first simulated frame to write (default 0)")
    parser.add_argument("--resolution", type=float, default=0.17,
                        help="horizontal laser resolution in degrees (default 0.17, the HDL-64E's)")
    parser.add_argument("--workers", type=int, default=2,
                        help="processes simulating frames (default 2); any number writes the same bytes")


def run(args) -> int:
    from cqp_env.sources.synthetic import load_profile
    from cqp_env.sources.synthetic.writer import write_synthetic_drive

    profile = load_profile(args.profile)  # a ProfileError names the file and the key
    for name in ("frames", "resolution", "workers"):
        if getattr(args, name) <= 0:
            raise SystemExit(f"cqp-env synth: --{name} must be > 0, got {getattr(args, name)}")
    for name in ("seed", "start"):
        if getattr(args, name) < 0:
            raise SystemExit(f"cqp-env synth: --{name} must be ≥ 0, got {getattr(args, name)}")
    path = write_synthetic_drive(profile, args.out, args.frames, seed=args.seed, start=args.start,
                                 resolution=args.resolution, workers=args.workers)
    print(path)
    return 0
