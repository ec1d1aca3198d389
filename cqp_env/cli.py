"""The `cqp-env` command: one sub-command per module of `cqp_env.commands`, each with `--help`."""
from __future__ import annotations

import argparse
import os
import sys

from cqp_env.commands import (compare, demo, oracle, prepare, report, reproduce, run, sweep, synth, train,
                              train_fcn)
from cqp_env.sources.spec import KITTI_ROOT_VARIABLE

# name -> module of cqp_env.commands providing HELP, configure(parser) and run(args) -> int
COMMANDS = {
    "prepare": prepare,
    "synth": synth,
    "train": train,
    "train-fcn": train_fcn,
    "run": run,
    "sweep": sweep,
    "report": report,
    "oracle": oracle,
    "reproduce": reproduce,
    "demo": demo,
    "compare": compare,
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cqp-env", description=__doc__.split("\n")[0])
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module in COMMANDS.items():
        sub = subparsers.add_parser(name, help=module.HELP, description=module.HELP)
        module.configure(sub)
        sub.set_defaults(_run=module.run)
    return parser


def main(argv=None) -> int:
    """Run one sub-command; bad input (every project error is a ValueError naming file, key and value, or a
    missing file) is reported as its message on stderr with exit status 2, not as a traceback."""
    args = build_parser().parse_args(argv)
    if getattr(args, "kitti", None):  # --kitti ROOT: for this process and every worker it starts
        os.environ[KITTI_ROOT_VARIABLE] = os.path.abspath(os.path.expanduser(args.kitti))
    try:
        return int(args._run(args) or 0)
    except (ValueError, FileNotFoundError) as error:
        print(f"cqp-env {args.command}: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
