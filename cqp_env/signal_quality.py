"""Signal quality of a segment: how right the self-supervised reference labels are against ground truth (S_agree
of Eq. 4.6, S_differ of Eq. 4.7), how much of the oracle's headroom the loss oracle reaches, and how well the
loss ranks Θs by accuracy. It tells a weak learning policy from a loss that cannot see the accuracy
(docs/oracle.md "Signal quality"); the oracle writes these figures beside the headroom.

Areas are ground-truth weights (`core.metrics.class_weights`: labelled pixels per class, or superpixel sizes on the
majority class), summed over the segment's frames.

>>> from cqp_env.crf import random_problem
>>> from cqp_env.core.metrics import class_weights
>>> problems = [random_problem(200, seed=s) for s in range(3)]
>>> quality = reference_quality(problems, [class_weights(p) for p in problems])
>>> 0 < quality["area_share"] < 1
True
"""
from __future__ import annotations

import argparse
import copy
import warnings

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES
from cqp_env.core.metrics import class_weights
from cqp_env.online.env import reference_option
from cqp_env.online.reference_guard import ReferenceGuard
from cqp_env.online.scenario_frames import ScenarioFrames
from cqp_env.scenarios import cut_mapping, load_scenario, scenario_path
# scipy.stats is imported inside rank_agreement: it is slow to load and only the oracle's ranking needs it

LINE_POINTS = 4         # Θs on the line from the frozen Θ to the oracle's, both ends included
MIN_HEADROOM = 0.005    # half a point of accuracy: below it the loss oracle's share of the headroom is NaN


def reference_quality(problems, truth) -> dict:
    """S_agree's share of the labelled area and its accuracy, overall and per reference class (its share of the
    reference area, its accuracy), and per S_p of S_differ its share of the labelled area and its error (the
    share of its area whose ground truth IS p), with the error pooled over the sets; NaN where an area is 0."""
    agree = np.zeros((N_CLASSES, N_CLASSES))   # reference class × ground-truth class, area
    differ = np.zeros((N_CLASSES, N_CLASSES))  # S_p × ground-truth class, area
    labelled = 0.0
    for problem, weights in zip(problems, truth):
        labelled += weights.sum()
        referenced = problem.agree >= 0
        np.add.at(agree, problem.agree[referenced], weights[referenced])
        differ += problem.differ.T.astype(np.float64) @ weights
    reference_area, in_differ = agree.sum(1), differ.sum(1)
    return {
        "area_share": _ratio(reference_area.sum(), labelled),
        "accuracy": _ratio(np.trace(agree), reference_area.sum()),
        "classes": {name: {"share": _ratio(reference_area[c], reference_area.sum()),
                           "accuracy": _ratio(agree[c, c], reference_area[c])} for c, name in enumerate(CLASS_NAMES)},
        "differ": {"error": _ratio(np.trace(differ), in_differ.sum()),
                   "classes": {name: {"share": _ratio(in_differ[p], labelled), "error": _ratio(differ[p, p], in_differ[p])}
                               for p, name in enumerate(CLASS_NAMES)}},
    }


def headroom_share(frozen: float, oracle: float, loss_oracle: float) -> float:
    """(loss oracle − frozen) / (oracle − frozen) accuracy: the share of the headroom the loss's own minimum
    reaches; NaN when the headroom is below MIN_HEADROOM or a figure is missing."""
    headroom = oracle - frozen
    return float((loss_oracle - frozen) / headroom) if headroom >= MIN_HEADROOM and np.isfinite(loss_oracle) else float("nan")


def sample_thetas(frozen, oracle, perturbations: int, spread: float, rng) -> list:
    """The Θs the loss ranks: LINE_POINTS Θs evenly spaced on the line from the frozen Θ to the oracle's (both
    ends included) and around each `perturbations` Θs multiplied componentwise by exp(spread·N(0, 1))."""
    frozen, oracle = np.asarray(frozen, dtype=np.float64), np.asarray(oracle, dtype=np.float64)
    thetas = []
    for t in np.linspace(0.0, 1.0, LINE_POINTS):
        centre = (1 - t) * frozen + t * oracle
        thetas += [centre] + [centre * np.exp(spread * rng.standard_normal(len(centre))) for _ in range(perturbations)]
    return thetas


def rank_agreement(losses, accuracies) -> float:
    """Spearman's ρ between −loss and accuracy over the sampled Θs: +1 when a lower loss always means a higher
    accuracy, −1 when it always means a lower one; NaN with fewer than three finite pairs or a constant side."""
    from scipy.stats import spearmanr

    losses, accuracies = np.asarray(losses, dtype=np.float64), np.asarray(accuracies, dtype=np.float64)
    finite = np.isfinite(losses) & np.isfinite(accuracies)
    if finite.sum() < 3 or np.ptp(losses[finite]) == 0 or np.ptp(accuracies[finite]) == 0:
        return float("nan")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(spearmanr(-losses[finite], accuracies[finite]).statistic)


def option_quality(scenario, references: str, run_seed: int = 0, cache_dir=None) -> dict:
    """{segment: reference_quality} of a scenario's frames for one run seed under the env's `references` option
    (a rule, optionally `+guard`). Under `+guard` each frame counts with the sets the guard drops once it has
    taken that frame in (in the env a frame is served in up to B windows, each with the guard's state then)."""
    rule, guarded = reference_option(references)
    frames = ScenarioFrames(load_scenario(scenario), cache_dir=cache_dir, run_seed=run_seed, references=rule)
    guard = ReferenceGuard() if guarded else None
    problems, truth = {}, {}
    for index in range(len(frames)):
        frame = frames.frame(index)
        problem = frame.problem
        if guard is not None:
            guard.observe_problem(problem)
            problem = copy.copy(problem)
            problem.agree = guard.apply(problem.agree)
        problems.setdefault(frame.segment, []).append(problem)
        truth.setdefault(frame.segment, []).append(class_weights(problem, frame.pixel_labels))
    return {segment: reference_quality(problems[segment], truth[segment]) for segment in problems}


def main(argv=None):
    """`python -m cqp_env.signal_quality SCENARIO [--worlds RANGE] [--frames N] [--seeds K...] [--references
    OPTION...]`: the references' area share and accuracy per segment, option and seed, as a Markdown table."""
    parser = argparse.ArgumentParser(prog="python -m cqp_env.signal_quality", description=main.__doc__)
    parser.add_argument("scenario")
    parser.add_argument("--worlds", default=None, help="training | calibration | evaluation (default: the scenario's)")
    parser.add_argument("--frames", type=int, default=None, help="cut every segment to its first N frames")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--references", nargs="+", default=["thesis", "laser", "laser-plda", "thesis+guard"])
    parser.add_argument("--cache", default=None, help="prepared-frame cache (default: $CQP_ENV_CACHE or ~/.cache/cqp-env)")
    args = parser.parse_args(argv)
    mapping = cut_mapping(load_scenario(scenario_path(args.scenario)), args.frames)
    if args.worlds:
        mapping["worlds"] = args.worlds
    print("| segment | references | seed | area | accuracy | per class: accuracy (share of the reference area) | S_differ error |")
    print("|---|---|---|---|---|---|---|")
    for seed in args.seeds:
        for references in args.references:
            for segment, quality in option_quality(mapping, references, seed, args.cache).items():
                classes = ", ".join(f"{name} {value['accuracy']:.2f} ({value['share']:.2f})"
                                    for name, value in quality["classes"].items() if value["share"] > 0)
                print(f"| {segment} | {references} | {seed} | {quality['area_share']:.3f} | {quality['accuracy']:.3f} "
                      f"| {classes} | {quality['differ']['error']:.3f} |")


def _ratio(part, whole) -> float:
    return float(part / whole) if whole > 0 else float("nan")


if __name__ == "__main__":
    main()
