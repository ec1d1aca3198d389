"""Benchmark of the hindsight oracle (`cqp-env oracle`) with the default budget (run with `nice -n 10`).

1. problems: one 300-frame problem-level segment at m = 1600, the drive_0071 stand-in of
   scenarios/problems_drive_0093_to_0071.yaml (pedestrian-zone class mix, vegetation and building biases);
2. simulated: a short simulated-frame segment (urban-traffic, 30 frames by default); preparing its frames
   (rendering + perception, cached) is timed apart from the oracle itself.

    nice -n 10 .venv/bin/python benchmarks/bench_oracle.py [--part problems simulated] [--frames 30]

Times are wall / CPU (time.process_time): wall time includes waiting for a core, CPU time does not.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from cqp_env.oracle import OracleBudget, scenario_oracles
from cqp_env.scenarios import load_scenario
from cqp_env.online.scenario_frames import ScenarioFrames

PROBLEMS = {"name": "bench_oracle_problems", "env": {"B": 5},
            "segments": [{"name": "drive_0071", "frames": 300, "seed": 71,
                          "problems": {"m": 1600, "class_mix": [4, 1, 0.6, 1.3, 1, 0.3, 1],
                                       "bias": [0, 0, 1.0, 2.0, 0, 0, 0]}}]}


def simulated(frames: int) -> dict:
    return {"name": "bench_oracle_simulated", "env": {"B": 5},
            "segments": [{"name": "urban", "source": "synthetic:urban-traffic", "frames": frames, "seed": 93}]}


def timed(label, scenario, cache):
    wall, cpu = time.perf_counter(), time.process_time()
    result = scenario_oracles(scenario, seed=0, cache_dir=cache, progress=False)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    for s in result["segments"]:
        print(f"{label}: {s['frames']} frames  oracle {wall:.1f} s wall / {cpu:.1f} s CPU  accuracy: frozen "
              f"{s['frozen']['accuracy']:.4f}, oracle {s['oracle']['accuracy']:.4f}, loss oracle "
              f"{s['loss_oracle']['accuracy']:.4f} (loss {s['frozen']['loss']:.1f} -> {s['loss_oracle']['loss']:.1f})")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--part", nargs="+", default=["problems", "simulated"], choices=["problems", "simulated"])
    parser.add_argument("--frames", type=int, default=30, help="frames of the simulated segment")
    parser.add_argument("--cache", default=str(Path(tempfile.gettempdir()) / "cqp-bench-oracle"),
                        help="perception cache of the simulated frames (kept, so reruns skip preparing)")
    args = parser.parse_args()
    print(f"budget: {OracleBudget()}")
    if "problems" in args.part:
        timed("problems m=1600", PROBLEMS, args.cache)
    if "simulated" in args.part:
        scenario = load_scenario(simulated(args.frames))
        wall = time.perf_counter()
        ScenarioFrames(scenario, cache_dir=args.cache).prepare()
        print(f"simulated: preparing {args.frames} frames (rendering + perception, or the cache) "
              f"{time.perf_counter() - wall:.1f} s wall")
        timed("simulated urban-traffic", scenario, args.cache)


if __name__ == "__main__":
    main()
