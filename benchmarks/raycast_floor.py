"""What open3d's ray casting alone costs a world frame: the floor under any bit-identical speed-up of the renderer.

    nice -n 10 .venv/bin/python benchmarks/raycast_floor.py                      # drive-0093, seed 3000, 5 frames

A world frame casts the camera's and the laser's rays for closest hits (with the hit triangles' normals and
uvs) and tests shadow and sky-cover rays for occlusion, against a ray-casting scene built anew each frame
(the road users move; Embree builds its BVH on the first cast). Each frame is rendered as the world renders it,
its closest-hit casts are timed and then cast once more on the built scene (the second cast is the traversal
alone; the first minus the second is the BVH build), and its occlusion tests are timed; rays, triangles and
open3d's threads (0: all cores) are counted. The extra casts are outside the frame's own figures.
"""
from __future__ import annotations

import argparse
import os
import time

from cqp_env.sources import open_source
from cqp_env.sources.synthetic import world


def instrumented(seconds: dict, counts: dict):
    """Wrap the world's scene build, closest-hit cast and occlusion test to count and time them (each cast is cast
    twice)."""
    build, cast, occluded = world._scene, world._cast, world.SyntheticDrive._occluded

    def timed_cast(scene, origins, directions):
        start = time.perf_counter()
        hits = cast(scene, origins, directions)
        seconds["first cast (BVH build + traversal)"] += time.perf_counter() - start
        start = time.perf_counter()
        cast(scene, origins, directions)
        seconds["second cast (traversal)"] += time.perf_counter() - start
        counts["closest-hit rays"] += len(directions)
        return hits

    def counted_scene(mesh, *args, **kwargs):
        counts["triangles"] += len(mesh.triangles)
        return build(mesh, *args, **kwargs)

    def timed_occluded(self, scene, hit_rays, normal, index, *args, **kwargs):
        start = time.perf_counter()
        blocked = occluded(self, scene, hit_rays, normal, index, *args, **kwargs)
        seconds["occlusion tests"] += time.perf_counter() - start
        counts["occlusion rays"] += len(index)
        return blocked

    world._scene, world._cast, world.SyntheticDrive._occluded = counted_scene, timed_cast, timed_occluded


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--world", default="synthetic:drive-0093?seed=3000", help="simulated source")
    parser.add_argument("--frames", type=int, default=5, help="frames timed after one warm-up frame")
    args = parser.parse_args()
    seconds = dict.fromkeys(("first cast (BVH build + traversal)", "second cast (traversal)", "occlusion tests"), 0.0)
    counts = dict.fromkeys(("closest-hit rays", "occlusion rays", "triangles"), 0)
    instrumented(seconds, counts)
    source = open_source(args.world)
    source.frame(0)  # warm-up: imports, compiled passes, the street's first chunks
    for table in (seconds, counts):
        for key in table:
            table[key] = 0
    load = os.getloadavg()[0]
    for index in range(1, args.frames + 1):
        source.frame(index)
    n = args.frames
    print(f"{args.world}, frames 1-{n}, open3d threads {source.drive.threads or 'all'} of {os.cpu_count()} cores, "
          f"load {load:.1f} -> {os.getloadavg()[0]:.1f}")
    print("| per frame | value |\n|---|---|")
    for key, value in seconds.items():
        print(f"| {key} | {1000 * value / n:.0f} ms |")
    build = seconds["first cast (BVH build + traversal)"] - seconds["second cast (traversal)"]
    traversal = seconds["second cast (traversal)"] + seconds["occlusion tests"]
    print(f"| BVH build | {1000 * build / n:.0f} ms |\n| casting without the build (traversal + occlusion) | "
          f"{1000 * traversal / n:.0f} ms |")
    print(f"| closest-hit rays | {counts['closest-hit rays'] // n:,} |\n| occlusion rays | "
          f"{counts['occlusion rays'] // n:,} |\n| triangles in the scene | {counts['triangles'] // n:,} |")


if __name__ == "__main__":
    main()
