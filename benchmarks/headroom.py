"""Headroom and lift on any scenario, over worlds: what the CRF adds to its unaries, and what Θ could add.

Per segment and run seed (one world per run seed under `--worlds`): macro F1 and accuracy of the pLDA argmax,
of the fused unary of Eq. 4.1, and of the CQP at Θ = 1 (the frozen learner); the hindsight oracle's
accuracy (cqp_env.oracle, fitted on the segment's ground truth) and the headroom oracle − frozen. Means
with 95 % intervals over run seeds; the per-world numbers go to `--json`.

    .venv/bin/python benchmarks/headroom.py scenarios/drive_0093.yaml --worlds evaluation --seeds 0 1 2 3 4 \
        --frames 30 --json out/headroom_0093.json

Frames are prepared through the perception cache (`--cache`), as the env prepares them. The evaluation table of
docs/domain_shift.md is the experiment `headroom` (cqp_env/experiments/headroom.py, whose scoring this uses);
this script runs the same study on any scenario (the dusk ladder's severity 1.0 there).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import yaml

from cqp_env.commands import scenario_for_run
from cqp_env.core.metrics import student_interval
from cqp_env.experiments.headroom import segment_scores
from cqp_env.online.env import SegmentationStream
from cqp_env.oracle import OracleBudget, scenario_oracles
from cqp_env.scenarios import derived_mapping
from cqp_env.core.storage import write_text_atomic


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenario")
    parser.add_argument("--worlds", default="evaluation", help="fixed, training, calibration or evaluation")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4], help="run seeds (one world each)")
    parser.add_argument("--frames", type=int, help="cut every segment to this many frames")
    parser.add_argument("--no-oracle", action="store_true", help="skip the hindsight oracle")
    parser.add_argument("--oracle-steps", type=int, default=OracleBudget.steps, help="Adam steps per oracle start")
    parser.add_argument("--oracle-restarts", type=int, default=OracleBudget.restarts, help="perturbed oracle starts")
    parser.add_argument("--cache", default=str(Path.home() / ".cache" / "cqp-env"), help="perception cache")
    parser.add_argument("--out", default="out/headroom", help="folder for the per-seed scenario copies")
    parser.add_argument("--json", help="write per-world and summary numbers here")
    args = parser.parse_args()

    source = Path(args.scenario)
    if args.frames:
        mapping = derived_mapping(source, name=f"{source.stem}_{args.frames}f")
        for segment in mapping["segments"]:
            segment["frames"] = args.frames
        source = write_text_atomic(Path(args.out) / f"{mapping['name']}.yaml", yaml.safe_dump(mapping, sort_keys=False))
    worlds = []
    for seed in args.seeds:
        scenario = scenario_for_run(source, seed, args.worlds, args.out)
        env = SegmentationStream(scenario, cache_dir=args.cache)
        env.reset(seed=seed)
        row = {"seed": seed, "world_seeds": [int(s) for s in env.scenario_frames.world_seeds], "segments": segment_scores(env)}
        if not args.no_oracle:
            budget = OracleBudget(steps=args.oracle_steps, restarts=args.oracle_restarts)
            oracle = scenario_oracles(scenario, seed=seed, cache_dir=args.cache, budget=budget, progress=False)
            for segment in oracle["segments"]:
                row["segments"][segment["name"]]["oracle"] = (segment["oracle"]["macro_f1"], segment["oracle"]["accuracy"])
        worlds.append(row)
        print(f"seed {seed} worlds {row['world_seeds']}: " + "; ".join(
            f"{name} " + " ".join(f"{m} {v[0]:.3f}/{v[1]:.3f}" for m, v in scores.items())
            for name, scores in row["segments"].items()), flush=True)

    summary = {}
    print(f"\n{source.name}, worlds {args.worlds}, run seeds {args.seeds}: macro F1 / accuracy, mean ± 95 % CI (t) over worlds")
    for name in worlds[0]["segments"]:
        summary[name] = {}
        for method in worlds[0]["segments"][name]:
            f1, accuracy = (student_interval([w["segments"][name][method][i] for w in worlds]) for i in (0, 1))
            summary[name][method] = {"macro_f1": f1, "accuracy": accuracy}
            print(f"  {name:<12}{method:<7} F1 {f1[0]:.3f} ± {f1[1]:.3f}   accuracy {accuracy[0]:.3f} ± {accuracy[1]:.3f}")
        lift = student_interval([w["segments"][name]["cqp"][0] - w["segments"][name]["unary"][0] for w in worlds])
        summary[name]["lift_f1"] = lift
        print(f"  {name:<12}unary → CQP lift in F1 {lift[0]:+.3f} ± {lift[1]:.3f}")
        if "oracle" in worlds[0]["segments"][name]:
            headroom = student_interval([w["segments"][name]["oracle"][1] - w["segments"][name]["cqp"][1] for w in worlds])
            summary[name]["headroom_accuracy"] = headroom
            print(f"  {name:<12}headroom (oracle − frozen accuracy) {headroom[0]:+.3f} ± {headroom[1]:.3f}")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"scenario": str(args.scenario), "worlds": args.worlds,
                                               "seeds": args.seeds, "frames": args.frames, "per_world": worlds,
                                               "summary": summary}, indent=1))


if __name__ == "__main__":
    main()
