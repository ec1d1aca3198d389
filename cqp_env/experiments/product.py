"""The product's commands as an experiment calls them: `cqp_env_command(["run", …])` parses the arguments with the
command's own parser (cqp_env.commands.NAME) and runs it, as `cqp-env run …` would."""
from __future__ import annotations

import argparse

from cqp_env.commands import contest, oracle, reproduce, run

COMMANDS = {"run": run, "oracle": oracle, "contest": contest, "reproduce": reproduce}


def cqp_env_command(argv: list) -> int:
    """Run `cqp-env ARGV` in this process; a failure (exit status other than 0) is raised naming the command."""
    name, *rest = argv
    parser = argparse.ArgumentParser(prog=f"cqp-env {name}", allow_abbrev=False)
    COMMANDS[name].configure(parser)
    status = int(COMMANDS[name].run(parser.parse_args(rest)) or 0)
    if status != 0:
        raise ValueError(f"cqp-env {' '.join(map(str, argv))}: exit status {status}")
    return status
