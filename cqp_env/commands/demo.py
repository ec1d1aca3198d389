"""`cqp-env demo`: the thesis's drive_0093 -> drive_0071 switch (Figures 4.8/4.9) on its simulated stand-ins,
at a size that finishes in minutes from a fresh clone (frames are prepared first), the hindsight oracle of its
segments with a small budget (headroom and regret), then the report table and one sentence on who won.
"""
from __future__ import annotations

import json
from pathlib import Path

import yaml

from cqp_env.commands.oracle import oracle_path
from cqp_env.online.scenario_frames import results_cache_dir
from cqp_env.oracle import OracleBudget, write_oracle_file
from cqp_env.perception.pipeline import PerceptionModels
from cqp_env.reproduce.chapter4.leaderboard import headroom, winner_sentence
from cqp_env.runs.report import write_report
from cqp_env.runs.runner import prepare_scenarios, sweep, sweep_tasks, write_text_atomic
from cqp_env.scenarios import SHIPPED_DIR, derived_mapping, load_scenario

HELP = "run the drive_0093 -> drive_0071 switch on simulated stand-ins and print the report"


def configure(parser):
    parser.add_argument("--out", default="results/demo", help="results folder (default results/demo)")
    parser.add_argument("--frames", type=int, default=60, help="frames per segment (default 60)")
    parser.add_argument("--workers", type=int, default=2, help="processes for preparing frames and running learners")
    parser.add_argument("--problems", action="store_true",
                        help="run the problem-level version of the switch (no perception, seconds)")
    parser.add_argument("--no-oracle", dest="oracle", action="store_false",
                        help="skip the hindsight oracle (the closing sentence then says the headroom is unknown)")


def run(args) -> int:
    if args.frames < 2:
        raise SystemExit(f"--frames must be ≥ 2, got {args.frames}")
    out = Path(args.out)
    problems = args.problems or not _perception_ready()
    source = SHIPPED_DIR / ("problems_drive_0093_to_0071.yaml" if problems else "drive_0093_to_0071.yaml")
    mapping = derived_mapping(source, name=f"demo_{source.stem}", seeds=[0], recovery_frames=min(args.frames, 50))
    for segment in mapping["segments"]:
        segment["frames"] = args.frames
    mapping["env"] = {**mapping.get("env", {}), "B": 5}
    scenario = write_text_atomic(out / f"demo_{source.stem}.yaml", yaml.safe_dump(mapping, sort_keys=False))
    print(f"demo: {source.name} with {args.frames} frames per segment -> {scenario}")
    if not problems:
        prepare_scenarios([scenario], out)
    tasks = sweep_tasks([scenario], None, None, out)
    sweep(tasks, workers=args.workers)
    oracle = _oracle(scenario, out) if args.oracle else None
    print(write_report(out))
    folder = out / mapping["name"]
    print(f"results: {folder}/ (a CSV per frame and a JSON summary per learner); "
          f"report: {folder / 'report.md'} with accuracy.png, theta_*.png and recovery.png")
    print(closing_sentence(tasks, oracle))
    return 0


DEMO_ORACLE = {"steps": 100, "restarts": 1}  # a third of the default budget: about a minute on the demo's frames


def _oracle(scenario, out) -> dict:
    """The demo's oracle file (run seed 0), fitted with DEMO_ORACLE's budget unless it exists."""
    spec = load_scenario(scenario)
    path = oracle_path(out, spec.name, 0)
    if not path.exists():
        return write_oracle_file(path, spec, 0, cache_dir=results_cache_dir(out), budget=OracleBudget(**DEMO_ORACLE))
    return json.loads(path.read_text())


def closing_sentence(tasks, oracle) -> str:
    """One sentence on the demo's table: the learner with the best recovery, its margin, the oracle's headroom."""
    recovery = {}
    for task in tasks:
        recovery.setdefault(task.learner, []).append(json.loads(task.summary_path.read_text())["recovery"])
    means = {learner: sum(values) / len(values) for learner, values in recovery.items()}
    return winner_sentence(means, None if oracle is None else headroom([oracle])[0], "In this demo")


def _perception_ready() -> bool:
    """Whether the perception models are installed; without them the demo runs the problem-level switch."""
    try:
        PerceptionModels.load()
    except FileNotFoundError as error:
        print(f"demo: perception models missing ({error}); running the problem-level version of the switch")
        return False
    return True
