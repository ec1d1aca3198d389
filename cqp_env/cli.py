"""The `cqp-env` command: one sub-command per module of `cqp_env.commands` (and `experiment`, of
`cqp_env.experiments`), each with `--help`."""
from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from importlib import metadata

import learners
from cqp_env.commands import unknown_options_message
from cqp_env.commands import (compare, contest, demo, oracle, prepare, report, reproduce, run, sweep, synth, train,
                              train_fcn, tune_learners, tune_loss)
from cqp_env.experiments import command as experiment
from cqp_env.sources.spec import KITTI_ROOT_VARIABLE
from cqp_env.core.workers import raise_interrupt

# name -> module of cqp_env.commands providing HELP, configure(parser) and run(args) -> int
COMMANDS = {
    "prepare": prepare,
    "synth": synth,
    "train": train,
    "train-fcn": train_fcn,
    "run": run,
    "sweep": sweep,
    "contest": contest,
    "report": report,
    "oracle": oracle,
    "reproduce": reproduce,
    "demo": demo,
    "compare": compare,
    "tune-loss": tune_loss,
    "tune-learners": tune_learners,
    "experiment": experiment,
}


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command; options are matched whole (no prefixes: `--learner` is not `--learners`)."""
    parser = argparse.ArgumentParser(prog="cqp-env", description=__doc__.split("\n")[0], allow_abbrev=False)
    parser.add_argument("--version", action="version", version=f"%(prog)s {installed_version()}")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module in COMMANDS.items():
        # argparse %-formats a sub-command's help (not its description): a literal "95 %" must be escaped
        sub = subparsers.add_parser(name, help=module.HELP.replace("%", "%%"), description=module.HELP,
                                    allow_abbrev=False)
        module.configure(sub)
        sub.set_defaults(_run=module.run)
    return parser


def parse(argv=None) -> argparse.Namespace:
    """The parsed command line; an option the command does not take is an error of that command (its usage,
    and the form it takes instead), not the top-level usage."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        sub = parser._subparsers._group_actions[0].choices[args.command]
        sub.error(unknown_options_message(args.command, sub, extra))
    return args


def installed_version() -> str:
    """The installed distribution's version (pyproject.toml's), or a note when cqp-env runs uninstalled."""
    try:
        return metadata.version("cqp-env")
    except metadata.PackageNotFoundError:
        return "(not installed: run from a source folder)"


def main(argv=None) -> int:
    """Run one sub-command; bad input (every project error is a ValueError naming file, key and value, or a
    missing file) is reported as its message on stderr with exit status 2, not as a traceback."""
    args = parse(argv)
    signal.signal(signal.SIGINT, signal.default_int_handler)  # even when started with SIGINT ignored (`cmd &`)
    signal.signal(signal.SIGTERM, raise_interrupt)  # SIGTERM stops as Ctrl-C does
    warnings.formatwarning = _one_line_warning
    if getattr(args, "kitti", None):  # --kitti ROOT: for this process and every worker it starts
        os.environ[KITTI_ROOT_VARIABLE] = os.path.abspath(os.path.expanduser(args.kitti))
    try:
        if getattr(args, "imports", None):  # --import: the user's policies, before any learner spec is checked
            args.imports = learners.import_policies(args.imports)
        return int(args._run(args) or 0)
    except (ValueError, FileNotFoundError) as error:
        print(f"cqp-env {args.command}: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # finished work is on disk (written atomically); workers were stopped
        print(f"\ncqp-env {args.command}: interrupted — rerun the same command to resume", file=sys.stderr)
        return 130


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    """Warnings as `cqp-env: warning: …` lines: the user needs the message, not the library's source line."""
    return f"cqp-env: warning: {message}\n"


if __name__ == "__main__":
    sys.exit(main())
