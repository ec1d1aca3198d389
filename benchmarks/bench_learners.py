"""Learners on a problem-level abrupt switch: post-switch recovery, accuracy and resets over seeds.

    nice -n 10 .venv/bin/python benchmarks/bench_learners.py [--scenario problems_switch_small] [--seeds 0 1]
        [--write-docs]

`--write-docs` puts the Markdown table, with the command that made it, into docs/learners.md between the
`<!-- NAME -->` and `<!-- /NAME -->` markers (NAME from `--marker`, default bench_learners), so the docs state
what the code gives.
"""
import argparse
import re
import sys
import time
from pathlib import Path

from cqp_env.core.storage import write_text_atomic
from cqp_env.testing import compare_learners

DOCS = Path(__file__).resolve().parents[1] / "docs" / "learners.md"

LEARNERS = ["frozen", "sgd:lr=0.001", "adagrad", "adagrad-reset", "drift-reset",
            "drift-reset:signal=unary_confidence,detector='page-hinkley:threshold=1,delta=0.02,min_instances=20'",
            "adadelta", "rmsprop", "adam:lr=0.01", "vsgd", "cocob"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="problems_switch_small")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--within", type=int, default=20, help="frames after the switch that recovery averages")
    parser.add_argument("--learners", nargs="+", default=LEARNERS)
    parser.add_argument("--loss", help="the env's loss (thesis, thesis-per-step, tuned or a loss file; default: the "
                                       "scenario's)")
    parser.add_argument("--write-docs", action="store_true", help=f"write the table into {DOCS.name}")
    parser.add_argument("--marker", default="bench_learners", help="name of the marked block it replaces")
    args = parser.parse_args()
    started = time.perf_counter()
    table = compare_learners(args.learners, args.scenario, seeds=tuple(args.seeds), within=args.within,
                             env_options={"loss": args.loss} if args.loss else None)
    print(table)
    seconds = time.perf_counter() - started
    print(f"{len(table.runs)} runs in {seconds:.0f} s")
    if args.write_docs:
        write_docs(table, " ".join(["benchmarks/bench_learners.py", *sys.argv[1:]]), seconds, args.marker)


def write_docs(table, command: str, seconds: float, marker: str):
    """Replace the text between a block's markers in docs/learners.md by the table and the command that made it."""
    markers = (f"<!-- {marker} -->", f"<!-- /{marker} -->")
    text = DOCS.read_text()
    start, end = (re.escape(m) for m in markers)
    if not re.search(f"{start}.*{end}", text, flags=re.S):
        raise SystemExit(f"{DOCS}: markers {markers} not found")
    block = (f"{markers[0]}\n`nice -n 10 .venv/bin/python {command}` ({len(table.runs)} runs, {seconds:.0f} s) — "
             f"scenario `{table.scenario}`, switches at frames {table.switch_frames}, recovery over the "
             f"{table.within} frames after the switch; mean ± 95 % t interval over run seeds:\n\n"
             f"{table.markdown()}\n{markers[1]}")
    write_text_atomic(DOCS, re.sub(f"{start}.*{end}", lambda _: block, text, flags=re.S))
    print(f"written: {DOCS}")


if __name__ == "__main__":
    main()
