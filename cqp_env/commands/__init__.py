"""Sub-commands of `cqp-env`: each module has HELP, configure(parser) and run(args) -> int."""
import difflib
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


def add_repeatable_option(parser, singular: str, plural: str, help: str, **kinds):
    """One command-line grammar for lists: `--PLURAL A B` and repeated `--SINGULAR A`, in any mix, both into
    `args.PLURAL` (None when neither is given), so what works for one command works for every other."""
    parser.add_argument(f"--{plural}", dest=plural, nargs="+", action="extend", help=f"{help} (or repeat --{singular})",
                        **kinds)
    parser.add_argument(f"--{singular}", dest=plural, action="append", help=f"one of --{plural}, repeatable", **kinds)


def add_learners_option(parser, help="learner specs; default: the scenario's learners"):
    """`--learners A B` / `--learner A` (repeatable) into args.learners."""
    add_repeatable_option(parser, "learner", "learners", help, metavar="NAME[:k=v,...]")


def add_import_option(parser):
    """`--import MODULE_OR_PATH` (repeatable) into args.imports: a user's policy module, imported by the command
    (cli.main) and by every worker process before it builds a learner."""
    parser.add_argument("--import", dest="imports", action="append", default=[], metavar="MODULE_OR_PATH",
                        help="a module or .py file that registers learners (@learners.register), loaded here and in "
                             "every worker; repeatable")


def add_seeds_option(parser, help="run seeds; default: the scenario's seeds"):
    """`--seeds 0 1` / `--seed 0` (repeatable) into args.seeds."""
    add_repeatable_option(parser, "seed", "seeds", help, type=int, metavar="K")


def twin(option: str) -> str:
    """`--learners` for `--learner` and back."""
    return option[:-1] if option.endswith("s") else option + "s"


def unknown_options_message(command: str, parser, extra) -> str:
    """What to say of arguments a command does not take: the form it takes instead, where there is one."""

    known = [option for action in parser._actions for option in action.option_strings]
    positional = [action.dest for action in parser._actions if not action.option_strings]
    words = []
    for k, item in enumerate(extra):
        option = item.split("=")[0]
        if not option.startswith("--"):
            if k == 0:  # values after an unknown option are its own
                words.append(f"unexpected argument {item!r}")
        elif twin(option) in known:
            words.append(f"{option}: `{command}` takes {twin(option)} (one value{'s' if twin(option).endswith('s') else ''})")
        elif option.rstrip("s") == "--scenario" and any(p.startswith("scenario") for p in positional):
            words.append(f"{option}: `{command}` takes its scenario{'s' if 'scenarios' in positional else ''} "
                         f"as positional arguments (cqp-env {command} {' '.join(p.upper() for p in positional)} …)")
        elif option.rstrip("s") in ("--learner", "--seed", "--scenario"):
            words.append(f"{option}: `{command}` takes no {option[2:].rstrip('s')}s")
        else:
            close = difflib.get_close_matches(option, known, n=1, cutoff=0.6)
            words.append(f"{option}: no such option" + (f" (did you mean {close[0]}?)" if close else ""))
    return "; ".join(words) + f"; see cqp-env {command} --help"


def add_backend_options(parser, workers: bool = True):
    """`--backend local|ray`, `--workers N` and `--address ADDR`: where a command's runs go (`workers=False`
    where the command's own --workers already says how many go at once, as the searches' does)."""
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="local: a process pool on this machine (default); ray: a Ray cluster (pip install "
                             "'.[ray]', docs/ray.md)")
    if workers:
        parser.add_argument("--workers", type=int, default=2, help="processes (local) or CPUs (ray); default 2")
    parser.add_argument("--address", help="Ray cluster address (default: start a local Ray)")


def add_cache_option(parser, out="OUT"):
    """`--cache DIR`, with the one default every command has (cqp_env.runs.runner.frames_cache)."""
    parser.add_argument("--cache", metavar="DIR", help=f"folder for prepared frames (default: $CQP_ENV_CACHE, else "
                                                       f"{out}/.cache)")


def add_kitti_option(parser):
    """`--kitti ROOT`: where `kitti:<date>_drive_<id>` drives are found (the CLI exports it as $CQP_ENV_KITTI)."""
    parser.add_argument("--kitti", metavar="ROOT",
                        help="KITTI raw root holding <date>/<date>_drive_<id>_sync "
                             "(default: $CQP_ENV_KITTI, else data/kitti/ under the working directory)")


def add_worlds_option(parser, default="the scenario's"):
    """`--worlds RANGE`: run on other worlds than the scenario's `worlds:`."""
    parser.add_argument("--worlds", metavar="RANGE",
                        choices=WORLDS, help="fixed (each segment's own seed) or a range of world seeds: training, calibration "
                             "or evaluation (run seed k gives segment i the seed base + 10·k + i); "
                             f"default: {default}")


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
