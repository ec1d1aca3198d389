"""Sub-commands of `cqp-env`: each module has HELP, configure(parser) and run(args) -> int."""
import dataclasses
from pathlib import Path

import yaml

import learners
from cqp_env.online.env import SegmentationStream
from cqp_env.scenarios import WORLDS, Scenario, fixed_worlds, load_scenario
from cqp_env.core.storage import write_text_atomic


def parse_overrides(items) -> dict:
    """`--set KEY=VALUE` strings -> dict, each VALUE read as YAML (so 0.5, 150, true, fd are typed)."""
    values = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--set {item!r}: expected KEY=VALUE")
        values[key.strip()] = yaml.safe_load(text)
    return values


def add_kitti_option(parser):
    """`--kitti ROOT`: where `kitti:<date>_drive_<id>` drives are found (the CLI exports it as $CQP_ENV_KITTI)."""
    parser.add_argument("--kitti", metavar="ROOT",
                        help="KITTI raw root holding <date>/<date>_drive_<id>_sync "
                             "(default: $CQP_ENV_KITTI, else data/kitti/ of the repository)")


def add_worlds_option(parser):
    """`--worlds RANGE`: run on other worlds than the scenario's `worlds:`."""
    parser.add_argument("--worlds", metavar="RANGE",
                        choices=WORLDS, help="fixed (each segment's own seed) or a range of world seeds: training, calibration "
                             "or evaluation (run seed k gives segment i the seed base + 10·k + i); "
                             "default: the scenario's")


def scenario_for_run(scenario, seed: int, worlds, out) -> Scenario:
    """The scenario a run with seed k runs (a Scenario, or a file read now): itself when its worlds are fixed and
    kept, else the scenario with the worlds of run seed k set as its segments' seeds (`fixed_worlds`), recorded
    as OUT/.scenarios/<name>__seed<k>.yaml — a record for the user; nothing reads it back."""
    scenario = load_scenario(scenario)
    if scenario.worlds == "fixed" and worlds in (None, "fixed"):
        return scenario
    fixed = fixed_worlds(scenario, seed, worlds)
    target = Path(out) / ".scenarios" / f"{fixed.name}__seed{seed}.yaml"
    write_text_atomic(target, yaml.safe_dump(fixed.document, sort_keys=False))
    return dataclasses.replace(fixed, path=target)


def check_runs(scenarios, learner_specs, overrides: dict, seeds=None, worlds=None) -> list:
    """Every scenario, learner spec, `--set` option and run seed of a command, checked before any work starts;
    returns the loaded scenarios, the ones the command runs (each file is read here, once). A bad one is a
    ValueError naming it, with a close match where there is one."""
    for spec in learner_specs or ():
        learners.check_spec(spec)
    loaded = []
    for path in scenarios:
        scenario = load_scenario(path)
        try:
            SegmentationStream(scenario, **overrides)
        except TypeError as error:
            raise ValueError(f"--set: {error}") from None
        for seed in seeds if seeds is not None else scenario.seeds:
            if worlds not in (None, "fixed") or scenario.worlds != "fixed":
                dataclasses.replace(scenario, worlds=worlds or scenario.worlds).world_seeds(seed)
        loaded.append(scenario)
    return loaded
