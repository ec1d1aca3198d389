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
from cqp_env.runs.learner_specs import short_labels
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
    print(f"demo: {source.name} with {args.frames} frames per segment, run seed 0 (illustrative worlds "
          f"{', '.join(str(s['seed']) for s in mapping['segments'])}) -> {scenario}")
    stage(1, "prepare", "no perception: random CRF problems" if problems
          else "simulated frames → CRF problems (cached under OUT/.cache; a second run skips this)")
    if not problems:
        prepare_scenarios([scenario], out)
    tasks = sweep_tasks([scenario], None, None, out)
    stage(2, "learners", f"{len(tasks)} learners through the stream, {args.workers} at a time: "
          + ", ".join(short_labels([t.learner for t in tasks]).values()))
    sweep(tasks, workers=args.workers, desc="learners")
    stage(3, "oracle", "the hindsight oracle: the best fixed Θ of each segment, fitted from its ground truth"
          if args.oracle else "skipped (--no-oracle)")
    oracle = _oracle(scenario, out) if args.oracle else None
    stage(4, "summary", "")
    print(write_report(out))
    print(closing_sentence(tasks, oracle))
    folder = out / mapping["name"]
    print("\nwritten:")
    for name, what in written_files(folder, scenario):
        print(f"  {name}  {what}")
    print(f"\nnext: {next_steps(source.stem)}")
    return 0


def next_steps(scenario: str) -> str:
    """The closing "next" line: the demo's own switch over five evaluation worlds, writing a policy, the options."""
    return (f"over five evaluation worlds with an interval: `cqp-env sweep {scenario} --worlds evaluation "
            "--seeds 0 1 2 3 4 --out results/eval` then `cqp-env report results/eval`; write a policy: "
            "docs/learners.md in the repository; every option: `cqp-env COMMAND --help`")

WHAT = {"accuracy.png": "per-frame accuracy of every learner (overall, with and without reference labels)",
        "recovery.png": "accuracy over the first frames after the switch",
        "regret.png": "cumulative regret to the hindsight oracle over frames",
        "report.md": "the tables above with the plots"}


def stage(number: int, name: str, what: str):
    """A heading for one of the demo's four stages."""
    print(f"\n== {number}/4 {name}" + (f": {what}" if what else "") + " ==", flush=True)


def written_files(folder: Path, scenario: Path) -> list:
    """(path, what it shows) of every file the demo wrote, in the order a reader opens them."""
    rows = [(str(scenario), "the scenario the demo ran (its frames per segment)")]
    rows += [(str(folder / name), what) for name, what in WHAT.items() if (folder / name).exists()]
    for path in sorted(folder.glob("theta_*.png")):
        rows.append((str(path), f"all 21 weights of Θ over frames ({path.stem[6:]})"))
    for path in sorted(folder.glob("oracle__*.json")):
        rows.append((str(path), "the oracle's fitted Θ, accuracies per segment and per frame"))
    csvs = sorted(folder.glob("*__seed*.csv"))
    if csvs:
        rows.append((f"{folder}/<learner>__seed0.csv, .json", f"per frame and summary of each run ({len(csvs)} runs)"))
    return rows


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
    labels = short_labels([task.learner for task in tasks])
    recovery = {}
    for task in tasks:
        recovery.setdefault(labels[task.learner], []).append(json.loads(task.summary_path.read_text())["recovery"])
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
