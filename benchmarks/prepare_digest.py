"""SHA-256 of every array of prepared frames, to show that a speed-up of `prepare_frame` leaves them identical bit for bit.

    nice -n 10 .venv/bin/python benchmarks/prepare_digest.py --out before.json                   # on the old code
    nice -n 10 .venv/bin/python benchmarks/prepare_digest.py --compare before.json               # on the new code

By default the real KITTI object frames of ../shared/data and the first frames of a simulated drive are
prepared with the shipped models and default settings; each FrameProblem field (superpixels, unary, plda,
fcn, edges, dissim, group, laser_hit, on_ground, agree, differ, gt, size) is hashed with its dtype and shape,
and so are the laser figures of `meta`. `--compare` exits 1 naming every field that differs.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tqdm import tqdm

from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, prepare_frame
from cqp_env.sources import open_source
from cqp_env.core.digests import array_digest, report_digests

KITTI_OBJECT = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "kitti_object"
FIELDS = ("superpixels", "unary", "plda", "fcn", "edges", "dissim", "group", "laser_hit", "on_ground", "agree",
          "differ", "gt", "size")
META = ("zeta", "ground_height", "ground_fitted", "laser_points", "laser_clusters", "laser_groups")


def frame_digests(problem) -> dict:
    """Digest of each FrameProblem field, and the laser figures of its meta as they are."""
    out = {name: array_digest(getattr(problem, name)) for name in FIELDS}
    out.update({f"meta.{key}": problem.meta.get(key) for key in META})  # a scanless frame has no laser figures
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", action="append", help="source spec (repeatable; default: the KITTI object "
                        "frames, synthetic:drive-0093?frames=3&seed=2000 and drive-0071?frames=2&seed=2001)")
    parser.add_argument("--out", help="write the digests to this JSON file")
    parser.add_argument("--compare", help="JSON file written by --out on other code: report fields that differ")
    args = parser.parse_args()
    sources = args.source or [str(KITTI_OBJECT), "synthetic:drive-0093?frames=3&seed=2000",
                             "synthetic:drive-0071?frames=2&seed=2001"]
    models, settings = PerceptionModels.load(), PerceptionSettings()
    digests = {}
    for spec in sources:
        source = open_source(spec)
        for i in tqdm(range(len(source)), desc=spec[-40:], unit="frame"):
            digests[f"{spec}#{i}"] = frame_digests(prepare_frame(source.frame(i), settings, models))
    if not report_digests(digests, args.out, args.compare):
        sys.exit(1)


if __name__ == "__main__":
    main()
