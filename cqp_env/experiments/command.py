"""`cqp-env experiment NAME [--quick] [--render]`: run a registered study, store its data in docs/results/ and
write its page's blocks from that data; `--list` names them all."""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

from cqp_env.core.storage import write_text_atomic
from cqp_env.experiments import study
from cqp_env.experiments.pages import rendered
from cqp_env.experiments.registry import experiment, listing
from cqp_env.experiments.study import REPO

HELP = ("run a study of docs/ by name: its data into docs/results/NAME.json, its page's tables from that data "
        "(--list: every experiment)")


def configure(parser):
    parser.add_argument("name", nargs="?", help="the experiment (see --list)")
    parser.add_argument("--list", action="store_true", help="one line per experiment: name, page, what it measures")
    parser.add_argument("--quick", action="store_true",
                        help="the small variant the tests compare (docs/results/NAME.quick.json); the page is left")
    parser.add_argument("--workdir", help="where the full run keeps its runs and frames, resumable "
                                          "(default out/experiments/NAME)")
    parser.add_argument("--render", action="store_true",
                        help="only rewrite the page's blocks from the stored data, running nothing")


def run(args) -> int:
    if args.list:
        print("\n".join(listing()))
        return 0
    if not args.name:
        raise ValueError("name an experiment or give --list")
    module = experiment(args.name)
    if not args.render:
        data = run_experiment(module, args.quick, Path(args.workdir or f"out/experiments/{args.name}"))
        print(f"written: {study.write_data(study.data_path(args.name, args.quick), data)}")
        if args.quick:
            return 0
    print(f"written: {write_page(args.name, module)}")
    return 0


def run_experiment(module, quick: bool, workdir: Path) -> dict:
    """The experiment's data with the conditions it ran under; the quick variant works in a fresh temporary folder
    (nothing of an earlier run is reused), the full one in `workdir`, resuming what it left."""
    started = time.perf_counter()
    if quick:
        with tempfile.TemporaryDirectory(prefix="cqp-env-experiment-") as scratch:
            data = module.run(module.PARAMETERS["quick"], Path(scratch))
    else:
        data = module.run(module.PARAMETERS["full"], workdir)
    data[study.CONDITIONS] = study.conditions(started)
    return data


def page_text(name: str, module) -> str:
    """The experiment's page as its stored data writes it."""
    page = REPO / module.PAGE
    return rendered(page.read_text(), name, module.blocks(study.read_data(study.data_path(name))), page)


def write_page(name: str, module):
    """Rewrite the experiment's page from its stored data; returns the page's path."""
    return write_text_atomic(REPO / module.PAGE, page_text(name, module))
