"""Benchmark of SegmentationStream and sweeps (run with `nice -n 10`, about 2-3 minutes on 2 cores).

1. env steps/s at m = 1600 (B = 10) with the autodiff and the finite-difference gradient (thesis: 70 ms
   per update step with finite differences in MATLAB);
2. one full Algorithm-6 frame: the B = 10 update steps of a window + segmenting the next frame, with the
   time split into gradient, reward (one forward solve per step) and segmentation; the random problems
   are drawn before the clock starts, so the frame is timed as on prepared frames;
3. sweep throughput: runs per second of the process pool with 2 workers against 1 worker.

    nice -n 10 .venv/bin/python benchmarks/bench_env.py [--quick]
    .venv/bin/python benchmarks/bench_env.py --frame        # the Algorithm-6 frame only (2. above), ~1 minute

Learner frames per second per core is 1 / the frame's CPU seconds: what one core gives a learner on prepared
frames.

On a machine busy with other work, a niced sweep only gets the idle CPU, however many workers it has:
the worker scaling shows only when the benchmark runs at the same priority as the rest. Times are given as
wall / CPU (time.process_time): wall time includes waiting for a core, CPU time does not.
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

import learners
from cqp_env.online.env import SegmentationStream
from cqp_env.runs.runner import sweep, sweep_tasks


def thesis_scenario(frames, m=1600, B=10, gradient="autodiff", reward="after"):
    return {"name": "bench", "segments": [{"name": "a", "problems": {"m": m}, "frames": frames, "seed": 1}],
            "env": {"B": B, "gradient": gradient, "reward": reward}}


def step_rate(gradient, steps, warmup_frames=10, reward="after"):
    """Steps/s (wall and CPU) and per-step seconds of gradient and reward, after the window has filled (B = 10)."""
    env = SegmentationStream(thesis_scenario(warmup_frames + steps // 10 + 3, gradient=gradient, reward=reward),
                             record_timing=True)
    obs, _ = env.reset(seed=0)
    # the frames drawn up front, as prepared frames would be: drawing random problems is not timed
    drawn = [env.scenario_frames.frame(i) for i in range(len(env.scenario_frames))]
    env.scenario_frames.frame = drawn.__getitem__
    learner = learners.make("adagrad")
    learner.reset(obs["theta"])
    for _ in range(sum(min(10, w + 1) for w in range(warmup_frames))):  # fill the window first
        obs, *_ = env.step(learner.step(obs))
    grad, reward, segment, windows, windows_cpu = [], [], [], [], []
    window_start, window_start_cpu = time.perf_counter(), time.process_time()
    start, start_cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        obs, _, terminated, _, info = env.step(learner.step(obs))
        grad.append(info["grad_time"])
        reward.append(info["reward_time"])
        if info.get("segmented"):
            segment.append(info["segment_time"])
            now, now_cpu = time.perf_counter(), time.process_time()
            windows.append(now - window_start)
            windows_cpu.append(now_cpu - window_start_cpu)
            window_start, window_start_cpu = now, now_cpu
        if terminated:
            break
    elapsed, elapsed_cpu = time.perf_counter() - start, time.process_time() - start_cpu
    return {"steps_per_s": len(grad) / elapsed, "steps_per_cpu_s": len(grad) / elapsed_cpu,
            "grad_s": np.median(grad), "reward_s": np.median(reward),
            "segment_s": np.median(segment) if segment else float("nan"),
            "frame_s": np.median(windows[1:]) if len(windows) > 1 else float("nan"),
            "frame_cpu_s": np.median(windows_cpu[1:]) if len(windows_cpu) > 1 else float("nan")}


def sweep_rate(workers, runs, out):
    scenario = Path(out) / "sweep.yaml"
    scenario.write_text(yaml.safe_dump({"name": "sweep", "segments": [
        {"name": "a", "problems": {"m": 1600}, "frames": 30, "seed": 1},
        {"name": "b", "problems": {"m": 1600, "bias": [0, 0, 0, 1.5, 0, 0, 0]}, "frames": 30, "seed": 2}],
        "env": {"B": 5}}))
    tasks = sweep_tasks([scenario], ["adagrad"], list(range(runs)), Path(out) / f"w{workers}")
    start = time.perf_counter()
    sweep(tasks, workers=workers, progress=False)
    return runs / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and runs")
    parser.add_argument("--frame", action="store_true", help="time the Algorithm-6 frame only")
    args = parser.parse_args()
    load = os.getloadavg()
    if args.frame:
        for reward in ("before", "after"):
            r = step_rate("autodiff", 200, reward=reward)
            print(f"Algorithm-6 frame (B = 10, m = 1600, reward={reward!r}): {1e3 * r['frame_s']:.1f} ms wall, "
                  f"{1e3 * r['frame_cpu_s']:.1f} ms CPU -> {1 / r['frame_cpu_s']:.1f} learner frames/s per core; "
                  f"load average {load[0]:.1f} -> {os.getloadavg()[0]:.1f}")
        return
    auto = step_rate("autodiff", 40 if args.quick else 100)
    fd = step_rate("fd", 10 if args.quick else 20)
    free = step_rate("autodiff", 40 if args.quick else 100, reward="before")
    print(f"m = 1600, B = 10, 25 solver iterations; load average {load[0]:.1f} -> {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} cores; rates and times as wall / CPU")
    for name, r in (("autodiff", auto), ("fd", fd)):
        print(f"  {name:8s}: {r['steps_per_s']:6.2f} / {r['steps_per_cpu_s']:6.2f} steps/s  (per step, wall: gradient "
              f"{1e3 * r['grad_s']:.1f} ms, reward {1e3 * r['reward_s']:.1f} ms; segmenting a frame "
              f"{1e3 * r['segment_s']:.1f} ms)")
    print(f"  autodiff / fd step rate: {auto['steps_per_s'] / fd['steps_per_s']:.1f}x / "
          f"{auto['steps_per_cpu_s'] / fd['steps_per_cpu_s']:.1f}x (gradient alone, wall: {fd['grad_s'] / auto['grad_s']:.1f}x)")
    print(f"  full Algorithm-6 frame (10 updates + segmenting the next frame), autodiff: {1e3 * auto['frame_s']:.0f} / "
          f"{1e3 * auto['frame_cpu_s']:.0f} ms; with reward='before' (no reward solve): {1e3 * free['frame_s']:.0f} / "
          f"{1e3 * free['frame_cpu_s']:.0f} ms ({free['steps_per_s']:.2f} / {free['steps_per_cpu_s']:.2f} steps/s)")
    out = tempfile.mkdtemp(prefix="bench_sweep_")
    try:
        runs = 2 if args.quick else 4
        one, two = sweep_rate(1, runs, out), sweep_rate(2, runs, out)
        print(f"sweep of {runs} runs (m = 1600, 60 frames, B = 5): 1 worker {one:.3f} runs/s, "
              f"2 workers {two:.3f} runs/s -> {two / one:.2f}x")
    finally:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
