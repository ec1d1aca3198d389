"""Per-frame preparation time split by stage (SLIC, features, classifiers, graph, laser, references), against
scikit-image's SLIC alone on the same frames in the same run, and the frame rate with several worker
processes, at full resolution.

    nice -n 10 .venv/bin/python benchmarks/bench_prepare.py                        # the real KITTI object frames
    nice -n 10 .venv/bin/python benchmarks/bench_prepare.py --source DRIVE --frames 10   # e.g. a `cqp-env synth` drive

Stage times come from FrameProblem.meta["timings"] of in-process runs after one warm-up frame (torch
initialises on first use): each stage's own work, wherever it ran; the whole frame is the wall clock of
`prepare_frame`, which runs the laser side and the FCN beside SLIC and the features; each frame is also segmented by `skimage.segmentation.slic` (n_segments=1600,
compactness=20, default threads: scikit-image is a test dependency), alternating with the preparation so
that both see the same load. `--passes` passes over the frames each give one ratio (whole preparation over
scikit-image's SLIC, summed over the frames), reported as median and range over the passes; stage times are
medians over every frame of every pass. The frame rate is measured with warm worker processes, each preparing
its share of the frames (repeated `--repeat` times). Last measured (docs/perception_image.md, "Speed"):
ratio 1.03 median over 20 passes (0.82–1.16) at load 19–25, against 1.99 (1.30–2.17) for the code before
the overlap and one-thread changes. `--untrained` times with randomly initialised models
of the shipped architecture when the shipped model files are absent (the cost does not depend on the weights).
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, prepare_frame
from cqp_env.sources import open_source

DEFAULT_SOURCE = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "kitti_object"
STAGES = ("slic", "features", "classifiers", "graph", "laser", "references")
_STATE = {}


def untrained_models(folder: Path):
    """Random-weight pLDA and FCN files of the shipped shapes, for timing only."""
    import torch

    from cqp_env.perception.features import N_FEATURES
    from cqp_env.perception.fcn import ForegroundFCN
    from cqp_env.perception.plda import PLDA

    rng = np.random.default_rng(0)
    PLDA().fit(rng.random((700, N_FEATURES)), np.arange(700) % 7).save(folder / "plda.npz")
    torch.manual_seed(0)
    ForegroundFCN().save(folder / "fcn.npz")
    return folder / "plda.npz", folder / "fcn.npz"


def _start(spec, plda, fcn):
    import torch

    torch.set_num_threads(1)
    _STATE.update(source=open_source(spec), models=PerceptionModels.load(plda, fcn), settings=PerceptionSettings())
    prepare_frame(_STATE["source"].frame(0), _STATE["settings"], _STATE["models"])  # warm-up


def _prepare(position):
    """Prepare one frame; returns the CPU seconds this process spent on it."""
    start = time.process_time()
    prepare_frame(_STATE["source"].frame(position), _STATE["settings"], _STATE["models"])
    return time.process_time() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", default=str(DEFAULT_SOURCE), help="source spec (default: the real KITTI object frames)")
    parser.add_argument("--frames", type=int, default=None, help="frames to use (default: all, at most 20)")
    parser.add_argument("--passes", type=int, default=5, help="passes over the frames in the stage timing")
    parser.add_argument("--workers", type=int, default=2, help="worker processes of the frame-rate run (0: skip it)")
    parser.add_argument("--repeat", type=int, default=2, help="passes over the frames in the frame-rate run")
    parser.add_argument("--plda"), parser.add_argument("--fcn")
    parser.add_argument("--untrained", action="store_true", help="time with random-weight models of the shipped shapes")
    args = parser.parse_args()

    source = open_source(args.source)
    n = min(len(source), args.frames or 20)
    plda, fcn = args.plda, args.fcn
    scratch = tempfile.TemporaryDirectory(prefix="bench-models-")  # removed when the run ends
    if args.untrained:
        plda, fcn = untrained_models(Path(scratch.name))
    models, settings = PerceptionModels.load(plda, fcn), PerceptionSettings()

    from skimage.segmentation import slic

    prepare_frame(source.frame(0), settings, models)  # warm-up
    frames = [source.frame(i) for i in range(n)]
    rows, reference, walls = [], [], []
    for _ in tqdm(range(args.passes), desc=f"stage timing, {n} frames a pass", unit="pass"):
        for frame in frames:
            start = time.perf_counter()
            slic(frame.image, n_segments=1600, compactness=20.0, start_label=0)
            reference.append(time.perf_counter() - start)
            start = time.perf_counter()
            problem = prepare_frame(frame, settings, models)
            walls.append(time.perf_counter() - start)
            rows.append([problem.meta["timings"][s] for s in STAGES])
    rows, reference, total = np.array(rows), np.array(reference), np.array(walls)
    ratios = total.reshape(args.passes, n).sum(1) / reference.reshape(args.passes, n).sum(1)
    print(f"source {source.identity}: {n} frames × {args.passes} passes, machine load average "
          f"{os.getloadavg()[0]:.1f} at the end, image {frame.image.shape[1]}×{frame.image.shape[0]}, "
          f"~{len(frame.points)} points, m ≈ {problem.m}")
    print(f"{'stage':<12}{'mean s':>9}{'median s':>10}{'share':>8}   (every frame of every pass)")
    for name, column in zip(STAGES, rows.T):
        print(f"{name:<12}{column.mean():>9.3f}{np.median(column):>10.3f}{column.sum() / rows.sum():>8.1%}")
    print(f"{'whole frame':<12}{total.mean():>9.3f}{np.median(total):>10.3f}   (wall clock of prepare_frame; the laser "
          f"side and the FCN run beside SLIC and the features, so the stages add up to more)")
    print(f"{'skimage SLIC':<12}{reference.mean():>9.3f}{np.median(reference):>10.3f}   (reference, same frames, same run)")
    print(f"whole preparation / scikit-image SLIC alone = {np.median(ratios):.2f} median over {args.passes} passes, "
          f"range {ratios.min():.2f}–{ratios.max():.2f} (target ≤ 1; per pass: {' '.join(f'{r:.2f}' for r in ratios)}); "
          f"all passes pooled {total.sum() / reference.sum():.2f}; / our SLIC stage {total.sum() / rows[:, 0].sum():.2f}")
    if args.workers < 1:
        return

    positions = [i for _ in range(args.repeat) for i in range(n)]
    with ProcessPoolExecutor(args.workers, initializer=_start, initargs=(args.source, plda, fcn)) as pool:
        list(pool.map(_prepare, range(args.workers)))  # every worker has started and warmed up
        load = os.getloadavg()[0]
        start = time.perf_counter()
        cpu = list(tqdm(pool.map(_prepare, positions), total=len(positions), desc=f"{args.workers} workers", unit="frame"))
        elapsed = time.perf_counter() - start
    print(f"{args.workers} workers: {len(positions)} frames in {elapsed:.1f} s = {len(positions) / elapsed:.2f} frames/s "
          f"wall clock (target ≥ 1; includes reading each frame), machine load average {load:.1f} at the start")
    print(f"CPU per frame in a worker {np.mean(cpu):.2f} s -> {args.workers / np.mean(cpu):.2f} frames/s "
          f"with {args.workers} otherwise idle cores")


if __name__ == "__main__":
    main()
