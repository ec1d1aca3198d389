"""The energy-domination finding: how good is the MAP of the very energy CQP maximises, against where CQP stops?

On tiny random problems (≤ MAX_REDUCED reduced nodes) the constrained MAP is found by enumeration (`exact`);
on real frames it is approximated by α-expansion with the laser segments as hard constraints (`map` in
inference.METHODS), whose agreement with `exact` the tiny problems also measure. If the MAP labels worse
than CQP's local optimum while scoring a higher objective, CQP's quality comes from stopping near its unaries,
not from optimising the energy.
"""
from __future__ import annotations

import numpy as np

from cqp_env.reproduce.chapter3.inference import PAIRWISE, theta_for
from cqp_env.crf import objective, solve
from cqp_env.crf import random_problem
from cqp_env.crf.reduction import reduce_problem
from cqp_env.reproduce.chapter3.worlds import plda_problem

MAX_REDUCED = 7  # 7⁷ ≈ 8·10⁵ labellings per enumeration
TINY_SIZE = 16   # superpixels of a tiny random problem (one laser segment of up to 16)


def tiny_problems(count: int, first_seed: int = 0) -> list:
    """`count` seeded pLDA-only random problems of TINY_SIZE superpixels reducing to ≤ MAX_REDUCED nodes, with seeds."""
    chosen, seed = [], first_seed
    while len(chosen) < count:
        problem = plda_problem(random_problem(TINY_SIZE, seed=seed, segment_size=TINY_SIZE, coverage=0.9))
        if reduce_problem(problem, PAIRWISE, True).w <= MAX_REDUCED:
            chosen.append((seed, problem))
        seed += 1
    return chosen


def size_accuracy(problem, labels) -> float:
    """Size-weighted share of superpixels with ground truth labelled with their true class."""
    known = problem.gt >= 0
    return float(np.average(labels[known] == problem.gt[known], weights=problem.size[known]))


def tiny_study(problems, weights) -> dict:
    """Per weight: objective and accuracy of the unary argmax, CQP, α-expansion (`map`) and the exact MAP."""
    solvers = {"unary": ("unary", {}), "cqp": ("cqp", {}), "map": ("hop", {"gamma_max": 1e6}), "exact": ("exact", {})}
    study = {}
    for weight in weights:
        theta = theta_for(weight)
        rows = []
        for seed, problem in problems:
            row = {"seed": seed}
            for name, (method, options) in solvers.items():
                labels = solve(problem, theta, method, pairwise=PAIRWISE, **options).labels
                value = objective(problem, theta, labels, constrained=True, pairwise=PAIRWISE)
                row[name] = {"accuracy": size_accuracy(problem, labels),
                             "objective": float(value) if np.isfinite(value) else None}
            rows.append(row)
        study[f"{weight:g}"] = {"problems": rows, "summary": tiny_summary(rows)}
    return study


def tiny_summary(rows) -> dict:
    """Mean accuracies, how often CQP beats / ties the exact MAP in accuracy, and α-expansion's optimality rate."""
    def mean(name):
        return float(np.mean([r[name]["accuracy"] for r in rows]))

    exact = np.array([r["exact"]["objective"] for r in rows])
    cqp_acc, exact_acc = (np.array([r[n]["accuracy"] for r in rows]) for n in ("cqp", "exact"))
    return {"accuracy": {name: mean(name) for name in ("unary", "cqp", "map", "exact")},
            "cqp_better": float(np.mean(cqp_acc > exact_acc + 1e-12)),
            "cqp_worse": float(np.mean(cqp_acc < exact_acc - 1e-12)),
            "cqp_objective_ratio": float(np.mean([r["cqp"]["objective"] / e for r, e in zip(rows, exact)])),
            "map_is_exact": float(np.mean([abs(r["map"]["objective"] - e) <= 1e-9 * max(1.0, abs(e))
                                           for r, e in zip(rows, exact)]))}


def frame_comparison(records_by_world: dict) -> dict:
    """On real frames ({world: {"cqp": records, "map": records}}): share of frames where the MAP approximation's
    constrained objective is ≥ CQP's, and the mean objective gap relative to CQP's."""
    higher, gaps = [], []
    for records in records_by_world.values():
        for cqp, best in zip(records["cqp"], records["map"]):
            a, b = cqp["objective_constrained"], best["objective_constrained"]
            if a is None or b is None:
                continue
            higher.append(b >= a)
            gaps.append((b - a) / max(1.0, abs(a)))
    return {"frames": len(gaps), "map_objective_at_least_cqp": float(np.mean(higher)) if higher else None,
            "map_objective_gain": float(np.mean(gaps)) if gaps else None}
