"""Per-stage profile of one frame against the car's 10 Hz: perception of real KITTI frames and of world frames
(render + perception), each next to scikit-image's SLIC on the same frame in the same run, on an otherwise
quiet machine and with a second job beside it.

    nice -n 10 .venv/bin/python benchmarks/realtime_profile.py                 # quiet, then with a second job
    nice -n 10 .venv/bin/python benchmarks/realtime_profile.py --beside 0      # quiet only

Three sets of frames, each with the model set its provenance names: the real object frame 000008 (scan, FCN),
the 19 real test frames of kitti_unizg (no scans: no laser side) and frames of a simulated world
(`--world`, render + perception). Each frame is prepared `--passes` times after one warm-up pass (numba and
torch compile or initialise on first use), alternating with `skimage.segmentation.slic` (n_segments=1600,
compactness=20) on the same image. Stage seconds are FrameProblem.meta["timings"] (each stage's own work,
wherever it ran: the laser side and the FCN run beside SLIC, so the stages add up to more than the frame) and,
for world frames, the renderer's geometry, ray casting and shading; "frame" is the wall clock of
`prepare_frame` (for world frames render + perception), "CPU" the process's CPU seconds over it (every
thread). Figures are medians over frames and passes; "ratio" is the frame's wall time over scikit-image's
SLIC, median over the passes of their sums. With `--beside N`, N more processes prepare frame 000008 in a
loop while the same measurement is repeated: the load of another job on a 2-core machine.
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from pathlib import Path

import numpy as np
from skimage.segmentation import slic

from cqp_env.perception.cache import source_model_set
from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, prepare_frame
from cqp_env.sources import open_source

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
OBJECT_000008 = DATA / "kitti_object_000008" / "training"
UNIZG_TEST = DATA / "kitti_unizg" / "test"
STAGES = ("slic", "features", "classifiers", "graph", "laser", "references")
RENDER = ("geometry", "raycast", "shading")


def frame_sets(world: str, world_frames: int):
    """(name, source, frame positions, renders) of each set: the world's frames are rendered in the loop."""
    sets = []
    if OBJECT_000008.is_dir():
        sets.append(("real 000008", open_source(str(OBJECT_000008)), [0], False))
    if UNIZG_TEST.is_dir():
        source = open_source(f"kitti:{UNIZG_TEST}")
        sets.append(("real test (19)", source, list(range(len(source))), False))
    source = open_source(f"{world}{'&' if '?' in world else '?'}frames={world_frames}")
    sets.append(("world frame", source, list(range(world_frames)), True))
    return sets


def profile(sets, passes: int) -> dict:
    """name -> {stage: median s, "frame", "cpu", "skimage": median s, "ratio": median, "ratios": per pass}."""
    settings, out = PerceptionSettings(), {}
    for name, source, positions, renders in sets:
        models = PerceptionModels.load(model_set=source_model_set(source))
        frames = None if renders else [source.frame(i) for i in positions]
        rows, walls, cpus, reference = [], [], [], []
        for repeat in range(passes + 1):  # the first pass warms up
            for k, position in enumerate(positions):
                start, start_cpu = time.perf_counter(), time.process_time()
                if renders:
                    drive = source.drive
                    before = dict(drive.timings)
                    frame = source.frame(position)
                    render = [drive.timings[key] - before[key] for key in RENDER]
                else:
                    frame, render = frames[k], []
                problem = prepare_frame(frame, settings, models)
                wall, cpu = time.perf_counter() - start, time.process_time() - start_cpu
                clock = time.perf_counter()
                slic(frame.image, n_segments=1600, compactness=20.0, start_label=0)
                if repeat:
                    reference.append(time.perf_counter() - clock)
                    walls.append(wall)
                    cpus.append(cpu)
                    rows.append(render + [problem.meta["timings"][stage] for stage in STAGES])
        rows, walls, reference = np.array(rows), np.array(walls), np.array(reference)
        ratios = walls.reshape(passes, -1).sum(1) / reference.reshape(passes, -1).sum(1)
        stages = (RENDER if renders else ()) + STAGES
        out[name] = {**dict(zip(stages, np.median(rows, axis=0))), "frame": float(np.median(walls)),
                     "cpu": float(np.median(cpus)), "skimage": float(np.median(reference)),
                     "ratio": float(np.median(ratios)), "ratios": ratios.tolist()}
    return out


def _second_job(stop):
    """Prepare frame 000008 (or a world frame without it) again and again until `stop` is set."""
    import torch

    torch.set_num_threads(1)
    source = open_source(str(OBJECT_000008)) if OBJECT_000008.is_dir() else open_source("synthetic:drive-0093?frames=1")
    frame, settings = source.frame(0), PerceptionSettings()
    models = PerceptionModels.load(model_set=source_model_set(source))
    while not stop.is_set():
        prepare_frame(frame, settings, models)


def table(results: dict) -> str:
    """Markdown table: a column per frame set, a row per stage (ms), then frame, CPU, scikit-image and ratio."""
    names = list(results)
    rows = [("render: " + stage, stage) for stage in RENDER] + [(stage, stage) for stage in STAGES]
    lines = ["| ms per frame | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for label, key in rows + [("frame (wall)", "frame"), ("CPU, all threads", "cpu"), ("scikit-image SLIC", "skimage")]:
        cells = [f"{1000 * results[n][key]:.0f}" if key in results[n] else "" for n in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    cells = [f"{results[n]['ratio']:.2f} ({min(results[n]['ratios']):.2f}–{max(results[n]['ratios']):.2f})" for n in names]
    lines.append("| frame / scikit-image SLIC: median (range over passes) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--passes", type=int, default=5, help="timed passes over each set's frames")
    parser.add_argument("--world", default="synthetic:drive-0093?seed=3000", help="simulated source of the world frames")
    parser.add_argument("--world-frames", type=int, default=5, help="world frames rendered and prepared a pass")
    parser.add_argument("--beside", type=int, default=1, help="processes of the second job (0: quiet run only)")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    sets = frame_sets(args.world, args.world_frames)
    for beside in sorted({0, args.beside}):
        stop = multiprocessing.get_context("spawn").Event()
        jobs = [multiprocessing.get_context("spawn").Process(target=_second_job, args=(stop,), daemon=True)
                for _ in range(beside)]
        for job in jobs:
            job.start()
        if jobs:
            time.sleep(15)  # the second job past its imports and warm-up
        load = os.getloadavg()[0]
        results = profile(sets, args.passes)
        stop.set()
        for job in jobs:
            job.join()
        print(f"\n{'quiet' if not beside else f'{beside} second job(s) beside'}: {args.passes} passes, "
              f"load average {load:.1f} at the start, {os.getloadavg()[0]:.1f} at the end, {os.cpu_count()} cores")
        print(table(results))


if __name__ == "__main__":
    main()
