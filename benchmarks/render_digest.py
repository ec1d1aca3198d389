"""SHA-256 of every array of rendered simulated frames, to show that a speed-up of the renderer leaves them identical bit for bit.

    nice -n 10 .venv/bin/python benchmarks/render_digest.py --out before.json                   # on the old code
    nice -n 10 .venv/bin/python benchmarks/render_digest.py --compare before.json               # on the new code

By default a set of drives at the default 0.17° resolution is rendered: the drive-0093 and drive-0071 stand-ins,
residential and rural, drive-0093 at dusk, urban-traffic with motion blur, a wet road, fog and dead rings, and
residential without sweep motion and with one casting thread; each at frame 0, the two frames either side of its
second chunk boundary (where the cached street changes) and the first after its third. Each Frame's image, points,
labels and point_labels is hashed with its dtype and shape, and so are its timestamp and meta. `--compare` exits 1
naming every array that differs.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
from dataclasses import replace

import numpy as np
from tqdm import tqdm

from cqp_env.core.digests import array_digest, report_digests
from cqp_env.sources.spec import SourceSpec
from cqp_env.sources.synthetic import SyntheticDrive
from cqp_env.sources.synthetic.layout import CHUNK_LENGTH
from cqp_env.sources.synthetic.motion import FRAME_RATE

FIELDS = ("image", "points", "labels", "point_labels")
# (name, source spec, casting threads, sweep motion)
CASES = (
    ("drive-0093", "synthetic:drive-0093?seed=2000", 0, True),
    ("drive-0071", "synthetic:drive-0071?seed=2001", 0, True),
    ("residential", "synthetic:residential?seed=3", 0, True),
    ("rural", "synthetic:rural?seed=7", 0, True),
    ("dusk", "synthetic:drive-0093?seed=94&shift=dusk:1.0", 0, True),
    ("blur-wet-fog", "synthetic:urban-traffic?seed=5&shift=motion_blur:1.0,wet_road:1.0,fog:0.5,ring_dropout:0.5",
     0, True),
    ("no-sweep-1-thread", "synthetic:residential?seed=11", 1, False),
)


def frame_digests(frame) -> dict:
    """Digest of each array of a Frame, and of its timestamp and meta."""
    out = {name: array_digest(getattr(frame, name)) for name in FIELDS}
    out["meta"] = hashlib.sha256(json.dumps([frame.timestamp, frame.meta], sort_keys=True).encode()).hexdigest()[:20]
    return out


def drive_of(spec: str, threads: int, sweep_motion: bool) -> SyntheticDrive:
    """The simulated drive of a source spec (overlays applied), with the given casting threads and sweep motion."""
    parsed = SourceSpec.parse(spec)
    profile = parsed.profile()
    if not sweep_motion:
        profile = replace(profile, lidar=replace(profile.lidar, sweep_motion=False))
    return SyntheticDrive(profile, seed=parsed.option("seed"), horizontal_resolution_deg=parsed.option("resolution"),
                          threads=threads)


def boundary_frames(drive: SyntheticDrive) -> list[int]:
    """Frame 0, the two frames either side of the ego vehicle's second chunk boundary and the first frame after
    its third (the first boundary may fall between frames 0 and 1)."""
    chunk = lambda i: int(np.floor(drive.ego.pose(i / FRAME_RATE)[0, 3] / CHUNK_LENGTH))
    boundaries = [i for i in range(1, 200) if chunk(i) != chunk(i - 1)]
    return [0, boundaries[1] - 1, boundaries[1], boundaries[2]]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", help="write the digests to this JSON file")
    parser.add_argument("--compare", help="JSON file written by --out on other code: report arrays that differ")
    args = parser.parse_args()
    digests = {}
    for name, spec, threads, sweep_motion in CASES:
        drive = drive_of(spec, threads, sweep_motion)
        for i in tqdm(boundary_frames(drive), desc=name, unit="frame"):
            digests[f"{name} {spec}#{i}"] = frame_digests(drive.frame(i))
    if not report_digests(digests, args.out, args.compare):
        sys.exit(1)


if __name__ == "__main__":
    main()
