"""`cqp-env oracle SCENARIO`: the hindsight oracle per segment (headroom over Θ = 1, regret of learners)."""
from __future__ import annotations

import json
from pathlib import Path

from cqp_env.commands import (add_backend_options, add_cache_option, add_kitti_option, add_seeds_option,
                              add_worlds_option, parse_overrides, scenario_for_run)
from cqp_env.oracle import OracleBudget
from cqp_env.runs.oracle_fits import OracleFile, fit_oracle_files
from cqp_env.runs.runner import frames_cache, learner_slug
from cqp_env.scenarios import load_scenario

HELP = "fit the hindsight oracle (best fixed Θ from ground truth) and the loss oracle per segment; resumable"


def configure(parser):
    parser.add_argument("scenario", help="scenario YAML file")
    parser.add_argument("--out", required=True, help="results folder (the one `run` and `sweep` write)")
    add_seeds_option(parser)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override an env option, as for `run` (the file is named after the overrides)")
    parser.add_argument("--budget", action="append", default=[], metavar="KEY=VALUE",
                        help="change the search budget (cqp_env.oracle.OracleBudget: fit_frames, batch, steps, "
                             "checkpoints, restarts, spread, lr, reg), e.g. --budget steps=100")
    parser.add_argument("--force", action="store_true", help="refit even when the oracle file exists")
    add_cache_option(parser)
    add_backend_options(parser)
    add_worlds_option(parser)
    add_kitti_option(parser)


def oracle_path(out_dir, scenario_name: str, seed: int, env_options=None):
    """OUT/<scenario>/oracle[__<option>=<value>...]__seed<k>.json, beside the runs of the same options and seed."""
    options = "".join(f"__{learner_slug(f'{k}={v}')}" for k, v in sorted((env_options or {}).items()))
    return Path(out_dir) / scenario_name / f"oracle{options}__seed{int(seed)}.json"


def run(args) -> int:
    overrides = parse_overrides(args.set)
    try:
        budget = OracleBudget(**parse_overrides(args.budget))
    except TypeError as error:
        raise ValueError(f"--budget: {error}") from None
    loaded = load_scenario(args.scenario)
    cache = frames_cache(args.out, args.cache)
    oracles = []
    for seed in args.seeds if args.seeds is not None else loaded.seeds:
        scenario = scenario_for_run(loaded, seed, args.worlds, args.out)  # as `run` runs it
        oracle = OracleFile(oracle_path(args.out, scenario.name, seed, overrides), scenario, int(seed), cache, budget,
                            overrides)
        if not args.force and oracle.current():
            print(f"{oracle.path}: exists, skipped (--force refits)")
            continue
        oracles.append(oracle)
    fit_oracle_files(oracles, backend=args.backend, workers=args.workers, address=args.address)
    for oracle in oracles:
        result = json.loads(oracle.path.read_text())
        for segment in result["segments"]:
            print(f"{oracle.scenario.name} seed {oracle.seed} {segment['name']:<16} frozen "
                  f"{segment['frozen']['accuracy']:.4f}  oracle {segment['oracle']['accuracy']:.4f}  "
                  f"loss oracle {segment['loss_oracle']['accuracy']:.4f}")
        print(f"written {oracle.path}")
    return 0
