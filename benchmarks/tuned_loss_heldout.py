"""The shipped `tuned` loss against `thesis` and the frozen Θ on held-out training worlds, world by world.

    nice -n 5 .venv/bin/python benchmarks/tuned_loss_heldout.py --seeds 20-23   # ~2 min at load 20, 2 workers

Runs adagrad-reset with the spec the tuned loss was chosen with (its provenance), adagrad-reset with the
thesis's η = 0.037, δ = 0.002, v = 10 under `thesis`, and `frozen`, on the training scenarios the loss was tuned
on, and prints the mean prequential accuracy with Student's 95 % interval over scenarios × run seeds and the
paired differences (the run seeds must be held out from the search: its record names the choosing ones).
"""
import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from cqp_env.commands.tune_loss import seed_range
from cqp_env.crf.loss_file import resolve_loss
from cqp_env.core.metrics import student_interval
from cqp_env.runs.tune_loss import LossSearch, Setting, _one_thread, episode_accuracies, training_scenarios

SCENARIOS = ("scenarios/training/drives_switch.yaml", "scenarios/training/drives_drift.yaml")


def settings() -> dict:
    tuned = resolve_loss("tuned")
    return {"tuned": Setting(tuned.weights, tuned.provenance["learner"]),
            "thesis": LossSearch().setting(LossSearch().first()), "frozen": Setting(tuned.weights, "frozen")}


def accuracy(job) -> float:
    name, path, seed = job
    return float(np.mean(episode_accuracies(training_scenarios([path])[0], settings()[name], seed)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", default="20-23", help="held-out run seeds (default 20-23: worlds 1200-1232)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    seeds = seed_range(args.seeds, "--seeds")
    jobs = [(name, path, seed) for name in settings() for path in SCENARIOS for seed in seeds]
    with ProcessPoolExecutor(args.workers, initializer=_one_thread) as pool:
        values = dict(zip(jobs, pool.map(accuracy, jobs)))
    per = {name: np.array([values[j] for j in jobs if j[0] == name]) for name in settings()}
    print(f"run seeds {args.seeds}, {len(SCENARIOS)} scenarios: mean prequential accuracy ± 95 % (Student)")
    for name, row in per.items():
        print(f"  {name:<8} {'%.4f ± %.4f' % student_interval(row)}")
    for a, b in (("tuned", "thesis"), ("tuned", "frozen"), ("thesis", "frozen")):
        diff = per[a] - per[b]
        print(f"  {a} − {b}: {'%+.4f ± %.4f' % student_interval(diff)} (ahead on {int((diff > 0).sum())} of {len(diff)})")


if __name__ == "__main__":
    main()
